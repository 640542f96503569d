"""What a campaign produced (:func:`inertia_lab.cli.campaign.run_campaign`), for its summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ['CampaignResult']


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
    #: The starting run: 'performance' (/vehicle/starting_performance), 'indirect_delta'
    #: (its status), 'rotating_masses' (parameter → value), 'sources' (parameter →
    #: 'measured' | 'config'), 'reached' (bool), 'wall_s'; {} without a starting run.
    starting: dict[str, Any] = field(default_factory=dict)
