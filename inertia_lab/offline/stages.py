"""The stages computed from the analyzers' results: δ and the GUM uncertainty budgets."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.delta_session import DeltaConfig, DeltaSession
from inertia_lab.estimation.uncertainty import UncertaintySettings, lab_uncertainty
from inertia_lab.offline.tables import format_delta
from inertia_lab.params import (default_params_file, load_node_parameters, node_parameters,
                                resolve)
from inertia_lab.params.delta import DELTA_SPECS, delta_config_from
from inertia_lab.params.gravitational import GRAVITATIONAL_SPECS
from inertia_lab.params.pendulum import PENDULUM_ESTIMATOR_SPECS, catalog_from, geometry_from
from inertia_lab.ros.delta_values import gravitational_gear, pendulum_inertias, results_dict

__all__ = ['DeltaStage', 'UncertaintyStage']


class DeltaStage:
    """δ per gear, δ_IVm and the δ(n_t), δ(v) curves (Eq. 9-14, 37) from the offline
    gravitational and pendulum results, fed to the same :class:`DeltaSession` the live
    ``delta_estimator`` feeds with the live ones."""

    name = 'delta'
    topics: tuple[str, ...] = ()

    def __init__(self, params_file: str | Path | None) -> None:
        self.config: DeltaConfig | None = None
        self.params: dict[str, Any] = {}
        self.error = ''
        # an unreadable file is an error (as for the other stages); a section that is
        # missing or invalid only means no δ
        given = load_node_parameters(params_file or default_params_file(), 'delta_estimator')
        try:
            self.params = dict(resolve(DELTA_SPECS, given, node='delta_estimator',
                                       ignore=('use_sim_time',)))
            self.config = delta_config_from(self.params)
        except ConfigError as err:
            # No (valid) vehicle description: the inertias stand, δ is reported as not computed.
            self.error = f'no δ: the vehicle configuration is invalid or missing ({err})'

    def compute(self, grav: Mapping[str, Any], pendulum: Mapping[str, Any]) -> dict[str, Any]:
        """The δ result dict (see :func:`~inertia_lab.ros.delta_values.results_dict`) plus the
        inputs used. ``grav``: the gravitational analyzer's result (its ``gears``);
        ``pendulum``: the pendulum analyzer's (its ``reduced``, text as published or numbers),
        read by the same :mod:`inertia_lab.ros.delta_values` as the live messages."""
        if self.config is None:
            return {'error': self.error, 'gears': {}, 'locked': {}, 'curves': {}}
        gears = grav.get('gears', {})
        session = DeltaSession(self.config)
        session.set_gravitational(gravitational_gear(g, v) for g, v in gears.items())
        reduced = pendulum.get('reduced')
        if reduced:
            session.set_pendulum(pendulum_inertias(reduced))
        results = session.results()
        # the inputs as given: every gear with a mean (N too, which has no δ)
        means = {g: v['mean_kg_m2'] for g, v in gears.items() if v.get('mean_kg_m2')}
        return {'inputs': {'I_TR_kg_m2': means,
                           'I_pr_kg_m2': _number_or_none(reduced, 'I_pr_kg_m2'),
                           'I_EP_kg_m2': _number_or_none(reduced, 'I_EP_kg_m2')},
                **results_dict(results)}

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """δ per gear and locked."""
        return format_delta(result, truth)


def _number_or_none(values: Mapping[str, Any] | None, key: str) -> float | None:
    value = (values or {}).get(key)
    return float(value) if value not in (None, '') else None


class UncertaintyStage:
    """GUM budgets with a seeded Monte Carlo check (:mod:`inertia_lab.estimation.uncertainty`)
    of I_echiv, the joint-fit I, every part's I, I_pr, I_EP and δ, from the other results;
    the input uncertainties are the ``u_*`` parameters of the estimators' sections."""

    name = 'uncertainty'
    topics: tuple[str, ...] = ()
    seed = 20200101

    def __init__(self, params_file: str | Path | None, delta: DeltaStage | None = None) -> None:
        g = node_parameters(GRAVITATIONAL_SPECS, params_file, 'gravitational_estimator')
        p = node_parameters(PENDULUM_ESTIMATOR_SPECS, params_file, 'pendulum_estimator')
        self.drum_radius_m = float(g['drum_radius_m'])
        self.gravity_m_s2 = float(g['gravity_m_s2'])
        self.geometry = geometry_from(p)
        self.catalog = catalog_from(p)
        delta = delta if delta is not None else DeltaStage(params_file)
        self.delta_config = delta.config
        d: dict[str, float] = {}
        if delta.config is not None:
            d = {k: float(delta.params[k])
                 for k in ('u_vehicle_mass_rel', 'u_track_mass_rel', 'u_sprocket_radius_m')}
        self.settings = UncertaintySettings(
            u_drop_mass_kg=float(g['u_drop_mass_kg']), u_drum_radius_m=float(g['u_drum_radius_m']),
            u_gravity_m_s2=float(g['u_gravity_m_s2']),
            u_platform_radius_m=float(p['u_platform_radius_m']),
            u_disk_radius_m=float(p['u_disk_radius_m']),
            u_wire_length_m=float(p['u_wire_length_m']),
            u_platform_mass_kg=float(p['u_platform_mass_kg']),
            u_part_mass_rel=float(p['u_part_mass_rel']),
            u_part_radius_m=float(p['u_part_radius_m']), u_rate_scale=float(p['u_rate_scale']),
            **d)

    def compute(self, grav: Mapping[str, Any] | None,
                pendulum: Mapping[str, Any] | None) -> dict[str, Any]:
        """The budgets (see :func:`~inertia_lab.estimation.uncertainty.lab_uncertainty`)."""
        return lab_uncertainty(grav, pendulum, self.settings, drum_radius_m=self.drum_radius_m,
                               gravity_m_s2=self.gravity_m_s2, geometry=self.geometry,
                               catalog=self.catalog, delta_config=self.delta_config,
                               rng=np.random.default_rng(self.seed))

    def format_text(self, result: Mapping[str, Any],
                    truth: Mapping[str, float] | None = None) -> str:
        """One line per quantity: value ± u, the 95 % interval, MC u, largest terms."""
        lines = ['Uncertainty (GUM, k = 2; Monte Carlo check)',
                 f'{"quantity":34s} {"value":>12s} {"u":>10s} {"95 % interval":>27s} '
                 f'{"u MC":>10s}  largest terms']
        for group in ('I_echiv', 'joint_fit', 'parts', 'reduced', 'delta'):
            for key, b in (result.get(group) or {}).items():
                mc = b.get('mc_u')
                lines.append(f'{group + " " + key:34s} {b["value"]:12.6g} {b["u"]:10.3g} '
                             f'[{b["ci95_low"]:12.6g}, {b["ci95_high"]:12.6g}] '
                             f'{mc if mc is not None else float("nan"):10.3g}  '
                             + ', '.join(b.get('largest_terms', [])))
        for e in result.get('errors', []):
            lines.append(f'not computed: {e}')
        return '\n'.join(lines)
