"""KindThrottle: one warning of each kind per period, each kind on its own."""

from __future__ import annotations

from dock_perception.throttle import KindThrottle


class Clock:
    """A clock the test sets."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_each_kind_has_its_own_period() -> None:
    """A second kind within the period is logged; the first kind again only after it."""
    clock = Clock()
    throttle = KindThrottle(5.0, clock)
    assert throttle.ready('encoding')
    clock.now = 0.3
    assert not throttle.ready('encoding') and throttle.ready('step')
    clock.now = 4.9
    assert not throttle.ready('encoding')
    clock.now = 5.0
    assert throttle.ready('encoding') and not throttle.ready('step')
    clock.now = 5.3
    assert throttle.ready('step')


def test_held_back_warnings_are_counted() -> None:
    """How many of a kind were not logged is kept until taken, per kind."""
    clock = Clock()
    throttle = KindThrottle(1.0, clock)
    for t in (0.0, 0.1, 0.2, 0.3):
        clock.now = t
        throttle.ready('size')
    throttle.ready('empty')
    assert throttle.take_held('size') == 3 and throttle.take_held('size') == 0
    assert throttle.take_held('empty') == 0


def test_a_zero_period_logs_everything() -> None:
    """warn_period_s 0: every warning is logged, on the real clock."""
    throttle = KindThrottle(0.0)
    assert all(throttle.ready('frame') for _ in range(3))
