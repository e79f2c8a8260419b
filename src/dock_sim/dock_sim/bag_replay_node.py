"""bag_replay: publish a bag's messages again, with their timing, a rate factor, or at once.

Publishers are created with each recorded type and publish the recorded CDR bytes unchanged,
with the reliability and durability the recorded publishers offered (`offered_qos_profiles`):
a latched topic is replayed transient-local, a best-effort one best effort; a bag without
recorded QoS is replayed reliable and volatile. Before the first message the node waits up to
`wait_for_subscribers_s` for a subscriber on every topic, and says so. With `clock:=true` it
publishes /clock from the bag's time (the recorded /clock if the bag has one, else ticks every
`clock_period_s` of bag time), so nodes with use_sim_time:=true run on bag time. `rate` 0
publishes as fast as it can, with keep-all publishers, so the writer drops nothing (a
subscriber that must see every message needs a queue as deep as the burst). A bag whose end
was cut (a killed recorder) is replayed up to the damage, with a warning saying what was lost.
The node exits once every subscriber has acknowledged every message.
"""

from __future__ import annotations

import time

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosReliability
from rosgraph_msgs.msg import Clock as ClockMsg

from dock_ros.params import declare_params, Param, ParamError
from dock_ros.run import run_node
from dock_sim.bags import BagError, open_bag
from dock_sim.ros_conversions import message_class

PARAMS = {
    'bag': Param('', 'Path of the bag folder (or .mcap file) to replay (required).'),
    'rate': Param(1.0, 'Playback speed factor; 0 publishes as fast as it can.', low=0.0),
    'clock': Param(False, 'Publish /clock from the bag time, for nodes with use_sim_time.'),
    'clock_period_s': Param(0.01, 'Bag time between generated /clock ticks.', low=0.0,
                            low_open=True),
    'topics': Param([], 'Only these topics (absolute names as in the bag; empty: every '
                    'topic).'),
    'wait_for_subscribers_s': Param(5.0, 'Before publishing, wait up to this long (wall time) '
                                    'for a subscriber on every topic.', low=0.0),
}

# How long to wait, at the end, for subscribers to acknowledge what was published.
_ACK_TIMEOUT = Duration(seconds=5)


def _time(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def replay_qos(recorded: tuple[Qos, ...], rate: float) -> QoSProfile:
    """The publisher QoS for a topic recorded with these offered profiles.

    Best effort only if every recorded publisher was; transient-local if any was (it still
    matches volatile subscribers), keeping as many messages as that publisher did (at least
    one: a latched value). Volatile topics keep 1000 messages, or all of them at rate 0.
    """
    best_effort = bool(recorded) and all(
        q.reliability == QosReliability.BEST_EFFORT for q in recorded)
    reliability = ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE
    latched = [q for q in recorded if q.durability == QosDurability.TRANSIENT_LOCAL]
    if latched:
        return QoSProfile(depth=max(1, *(q.depth for q in latched)), reliability=reliability,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if rate:
        return QoSProfile(depth=1000, reliability=reliability)
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=reliability)


class BagReplayer(Node):
    """Publish a recorded bag, then exit."""

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_replay', **kwargs)
        p = declare_params(self, PARAMS)
        if not p['bag']:
            raise ParamError('parameter bag is required: --ros-args -p bag:=PATH')
        self.params = p
        bag = open_bag(p['bag'])
        if bag.damage:
            self.get_logger().warning(f'{p["bag"]}: {bag.damage}')
        self.messages = list(bag.messages(p['topics'] or None))
        self._topic_publishers = {}
        for topic in sorted({m.topic for m in self.messages}):
            info = bag.topics[topic]
            self._topic_publishers[topic] = self.create_publisher(
                message_class(info.msgtype), topic, replay_qos(info.qos, p['rate']))
        self._recorded_clock = '/clock' in self._topic_publishers
        self._clock_pub = self._topic_publishers.get('/clock') or (
            self.create_publisher(ClockMsg, '/clock', 10) if p['clock'] else None)
        self.get_logger().info(f'replaying {len(self.messages)} messages of '
                               f'{sorted(self._topic_publishers)} from {p["bag"]}')
        self.create_timer(0.0, self._replay_once)

    def _replay_once(self) -> None:
        self.wait_for_subscribers()
        published = self.play()
        self.get_logger().info(f'published {published} messages')
        raise SystemExit(0)

    def wait_for_subscribers(self) -> None:
        """Give late subscribers a chance to match before the first message."""
        wait = self.params['wait_for_subscribers_s']
        topics = [t for t in self._topic_publishers if t != '/clock']

        def missing() -> list[str]:
            return [t for t in topics if self._topic_publishers[t].get_subscription_count() == 0]

        if not missing() or not wait:
            return
        self.get_logger().info(f'waiting up to {wait:g} s for a subscriber on each of '
                               f'{missing()}')
        deadline = time.monotonic() + wait
        while missing() and time.monotonic() < deadline:
            time.sleep(0.05)
        if missing():
            self.get_logger().info(f'no subscriber on {missing()} after {wait:g} s: '
                                   'publishing anyway')

    def play(self) -> int:
        """Publish every message at its time; return how many were published."""
        if not self.messages:
            return 0
        t0 = self.messages[0].time_ns
        wall0 = time.monotonic()
        tick, tick_ns = t0, round(self.params['clock_period_s'] * 1e9)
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
        if self.params['rate']:
            time.sleep(max(0.0, wall0 + offset_ns * 1e-9 / self.params['rate']
                           - time.monotonic()))


def main(args=None) -> None:
    run_node(BagReplayer, args, name='bag_replay', refusals=(BagError,))


if __name__ == '__main__':
    main()
