"""At most one warning of each kind per period, so one fault does not hide another."""

from __future__ import annotations

import time
from typing import Callable

__all__ = ['KindThrottle']


class KindThrottle:
    """Decide which warnings to log: the first of each kind, then one per `period_s` per kind."""

    def __init__(self, period_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.period_s = period_s
        self._clock = clock
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def ready(self, kind: str) -> bool:
        """True when a warning of this kind should be logged now."""
        now = self._clock()
        last = self._last.get(kind)
        if last is not None and now - last < self.period_s:
            self._held[kind] = self._held.get(kind, 0) + 1
            return False
        self._last[kind] = now
        return True

    def take_held(self, kind: str) -> int:
        """How many of this kind were held back since it was last logged; resets the count."""
        return self._held.pop(kind, 0)
