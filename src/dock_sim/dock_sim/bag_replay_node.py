"""bag_replay: publish a bag's messages again, with their timing, a rate factor, or at once.

Publishers are created with each recorded type and publish the recorded CDR bytes unchanged.
With `clock:=true` the node publishes /clock from the bag's time (the recorded /clock if the bag
has one, else ticks every `clock_period_s` of bag time), so nodes with use_sim_time:=true run
on bag time. `rate` 0 publishes as fast as it can, with reliable keep-all publishers, so the
writer drops nothing (a subscriber that must see every message needs a queue as deep as the
burst). The node exits once every subscriber has acknowledged every message.
"""

from __future__ import annotations

import dataclasses
import time

import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile
from rosgraph_msgs.msg import Clock as ClockMsg

from dock_sim.bags import read_bag
from dock_sim.ros_conversions import message_class


@dataclasses.dataclass(frozen=True)
class ReplayParams:
    """bag_replay's parameters, read once at start."""

    bag: str
    rate: float
    clock: bool
    clock_period_s: float
    topics: list[str]
    wait_for_subscribers_s: float


# How long to wait, at the end, for subscribers to acknowledge what was published.
_ACK_TIMEOUT = Duration(seconds=5)


def _time(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class BagReplayer(Node):
    """Publish a recorded bag."""

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_replay', **kwargs)
        describe = {
            'bag': ('', 'Path of the bag folder to replay.'),
            'rate': (1.0, 'Playback speed factor; 0 publishes as fast as it can.'),
            'clock': (False, 'Publish /clock from the bag time, for nodes with use_sim_time.'),
            'clock_period_s': (0.01, 'Bag time between generated /clock ticks.'),
            'topics': ([''], 'Only these topics (empty: every topic of the bag).'),
            'wait_for_subscribers_s': (5.0, 'Wait up to this long for a subscriber per topic.'),
        }
        for name, (default, description) in describe.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=description))
        p = ReplayParams(**{n: self.get_parameter(n).value for n in describe})
        if not p.bag:
            raise ValueError('parameter bag is required: --ros-args -p bag:=PATH')
        if p.rate < 0:
            raise ValueError(f'rate must be >= 0, got {p.rate}')
        self.params = p
        self.messages = list(read_bag(p.bag, [t for t in p.topics if t] or None))
        qos = QoSProfile(depth=1000) if p.rate else QoSProfile(
            history=HistoryPolicy.KEEP_ALL, depth=1)
        self._topic_publishers = {}
        for m in self.messages:
            if m.topic not in self._topic_publishers:
                self._topic_publishers[m.topic] = self.create_publisher(
                    message_class(m.msgtype), m.topic, qos)
        self._recorded_clock = '/clock' in self._topic_publishers
        self._clock_pub = self._topic_publishers.get('/clock') or (
            self.create_publisher(ClockMsg, '/clock', 10) if p.clock else None)
        self.get_logger().info(f'replaying {len(self.messages)} messages of '
                               f'{sorted(self._topic_publishers)} from {p.bag}')

    def wait_for_subscribers(self) -> None:
        """Give late subscribers a chance to match before the first message."""
        deadline = time.monotonic() + self.params.wait_for_subscribers_s
        while time.monotonic() < deadline and not all(
                pub.get_subscription_count() > 0 for topic, pub in self._topic_publishers.items()
                if topic != '/clock'):
            time.sleep(0.05)

    def play(self) -> int:
        """Publish every message at its time; return how many were published."""
        if not self.messages:
            return 0
        t0 = self.messages[0].time_ns
        wall0 = time.monotonic()
        tick, tick_ns = t0, round(self.params.clock_period_s * 1e9)
        generate_clock = self._clock_pub is not None and not self._recorded_clock
        for m in self.messages:
            while generate_clock and tick <= m.time_ns:
                self._wait_until(wall0, tick - t0)
                self._clock_pub.publish(ClockMsg(clock=_time(tick)))
                tick += tick_ns
            self._wait_until(wall0, m.time_ns - t0)
            self._topic_publishers[m.topic].publish(m.data)
        for publisher in self._topic_publishers.values():
            publisher.wait_for_all_acked(_ACK_TIMEOUT)
        return len(self.messages)

    def _wait_until(self, wall0: float, offset_ns: int) -> None:
        if self.params.rate:
            time.sleep(max(0.0, wall0 + offset_ns * 1e-9 / self.params.rate - time.monotonic()))


def main(args=None) -> None:
    rclpy.init(args=args)
    node = BagReplayer()
    try:
        node.wait_for_subscribers()
        published = node.play()
        node.get_logger().info(f'published {published} messages')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
