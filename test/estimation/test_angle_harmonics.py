"""The encoder's once- and twice-per-revolution angle error terms, alone
(inertia_lab.estimation.angle_harmonics): columns, the score test and amplitudes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inertia_lab.errors import ConfigError
from inertia_lab.estimation.angle_harmonics import amplitudes, coefficient_names, columns, \
    score_chi2


def test_columns_are_the_signed_sines_and_cosines_of_each_order() -> None:
    a = np.array([0.0, 0.5, 2.0])
    c = columns(a, direction=-1.0)
    assert c.shape == (3, 4)
    np.testing.assert_allclose(c[:, 0], -np.sin(a))
    np.testing.assert_allclose(c[:, 3], -np.cos(2 * a))
    assert coefficient_names() == ('a1', 'b1', 'a2', 'b2')
    with pytest.raises(ConfigError):
        columns(a, orders=(0,))


def test_amplitude_and_phase_are_those_of_a_sin_plus_b_cos() -> None:
    q = 2 * math.pi / 4096
    e, phi = 3.0, 0.4                     # e q sin(θ + φ) = e q cos φ sin θ + e q sin φ cos θ
    got = amplitudes([e * q * math.cos(phi), e * q * math.sin(phi), 0.0, -q], q)
    assert got['e1_counts'] == pytest.approx(e)
    assert got['phase1_rad'] == pytest.approx(phi)
    assert got['e2_counts'] == pytest.approx(1.0)
    assert got['phase2_rad'] == pytest.approx(-math.pi / 2)      # -q cos 2θ = q sin(2θ - π/2)
    with pytest.raises(ConfigError):
        amplitudes([1.0], q)


def test_the_score_test_sees_a_periodic_residual_and_not_white_noise() -> None:
    rng = np.random.default_rng(4)
    n = 4000
    angle = np.linspace(0.0, 60.0, n)
    basis = np.linalg.qr(np.column_stack([np.ones(n), angle, angle ** 2]))[0]
    white = rng.standard_normal(n)
    white -= basis @ (basis.T @ white)            # a converged fit's residual: ⊥ its Jacobian
    h = columns(angle)
    quiet, _ = score_chi2(white, h, basis)
    assert quiet < 30.0                           # χ²(4): P(> 30) ~ 5e-6
    true = np.array([0.5, -0.2, 0.1, 0.0])
    loud, coef = score_chi2(white - h @ true, h, basis)
    assert loud > 100.0
    np.testing.assert_allclose(coef, true, atol=0.05)
    # terms the fit's own columns already hold are not identifiable: no score
    same = np.column_stack([np.ones(n), angle, angle ** 2, angle ** 2 + 1.0])
    assert score_chi2(white, same, basis)[0] == 0.0
