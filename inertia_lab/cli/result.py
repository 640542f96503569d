"""What a campaign produced (:func:`inertia_lab.cli.campaign.run_campaign`), for its summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TypedDict

__all__ = ['CampaignResult', 'StartingRun']


class StartingRun(TypedDict, total=False):
    """The starting run of a campaign, as :attr:`CampaignResult.starting` holds it."""

    #: /vehicle/starting_performance (key → value).
    performance: dict[str, str]
    #: /estimates/indirect_delta/status (key → value).
    indirect_delta: dict[str, str]
    #: vehicle_dynamics parameter → the rotating mass it ran with (kg·m²).
    rotating_masses: dict[str, float]
    #: vehicle_dynamics parameter → 'measured' | 'config'.
    sources: dict[str, str]
    #: The top gear and the target speed (and the lock-up, if any) were reached.
    reached: bool
    #: Wall time of the starting run (s).
    wall_s: float


@dataclass
class CampaignResult:
    """What a campaign produced."""

    bag: Path
    runs: list[dict[str, str]] = field(default_factory=list)
    wall_s: float = 0.0
    lab_s: float = 0.0
    published: dict[str, int] = field(default_factory=dict)
    estimates: list[dict[str, str]] = field(default_factory=list)
    params_file: Path | None = None
    #: The starting run (:class:`StartingRun`); {} without a starting run.
    starting: StartingRun = field(default_factory=StartingRun)
