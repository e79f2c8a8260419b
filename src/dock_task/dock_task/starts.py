"""Where trials start: the start distributions of the simulated worlds' presets.

A start is drawn as a distance d from the square, a position angle phi from the wall's normal
(the robot at (d cos phi, d sin phi) in the square's frame, the wall along the y axis) and a
bearing alpha of the square as the robot sees it, each uniform in its range.
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ['START_PRESETS', 'StartDistribution']


@dataclasses.dataclass(frozen=True)
class StartDistribution:
    """Uniform ranges of the start's distance, position angle and bearing."""

    start_distance_m: tuple[float, float] = (1.2, 2.6)
    """Start distance, uniform in this range."""
    start_position_deg: float = 40.0
    """Start position angle from the wall's normal, uniform in +-this."""
    start_alpha_deg: float = 30.0
    """Start bearing alpha, uniform in +-this."""

    def __post_init__(self) -> None:
        low, high = self.start_distance_m
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high):
            raise ValueError(f'start_distance_m must be (low, high) with 0 < low <= high, got '
                             f'{self.start_distance_m}')
        for name in ('start_position_deg', 'start_alpha_deg'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 <= value < 90):
                raise ValueError(f'{name} must be in [0, 90), got {value}')


START_PRESETS: dict[str, StartDistribution] = {
    # Starts across the room, 1.2-2.6 m away and up to 30 deg off: the harder world.
    'wide': StartDistribution(),
    # The paper's "random position in the vicinity of the docking station" (Section V.A).
    'vicinity': StartDistribution(start_distance_m=(0.6, 1.5), start_position_deg=30.0,
                                  start_alpha_deg=15.0),
}
"""Named start distributions of the simulated worlds (dock_sim's presets)."""
