"""bag_record: record topics of the graph to a rosbag2 (MCAP or sqlite3), byte for byte.

Subscribes to each listed topic as raw CDR once a publisher appears, with the publishers'
reliability (a best-effort camera is recorded best effort) and durability (a latched topic,
all of whose publishers are transient-local, is recorded transient-local, so its value from
before the recorder joined is in the bag); `dock/trial` always with TRIAL_QOS, so the events
of a trial already running are recorded too. The publishers' QoS profiles are written to the
bag (`offered_qos_profiles`), for bag_replay and `ros2 bag play`. Each message is written with
its receive time on the node's clock (sim time under use_sim_time:=true).

Every `flush_period_s` of wall time the bag is put on disk (an MCAP chunk, metadata.yaml
refreshed), so a recorder killed with SIGKILL loses at most that much. The bag is finished on
Ctrl-C, SIGTERM or after `duration_s`.
"""

from __future__ import annotations

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)

from dock_ros.params import declare_params, Param, ParamError
from dock_ros.qos import TRIAL_QOS
from dock_ros.run import run_node
from dock_sim.bags import BagError, BagWriter, COMPRESSIONS, STORAGES
from dock_sim.ros_conversions import message_class

DEFAULT_TOPICS = ['camera/image_raw', 'camera/camera_info', 'sim/ground_truth',
                  'dock/observation', 'dock/trial', 'dock/transition', 'cmd_vel']

PARAMS = {
    'output': Param('', 'Path of the new bag folder (required; it must not exist). Put it '
                    'under results/, not in the tracked bags/.'),
    'topics': Param(DEFAULT_TOPICS, "Topics to record (relative names resolve in the node's "
                    'namespace).'),
    'storage': Param('mcap', 'Storage plugin.', choices=tuple(STORAGES)),
    'compression': Param('none', 'zstd: MCAP chunk compression (sqlite3: per message).',
                         choices=COMPRESSIONS),
    'duration_s': Param(0.0, "Stop after this long on the node's clock (0: until Ctrl-C).",
                        low=0.0),
    'flush_period_s': Param(1.0, 'Put the bag on disk this often (wall time): a crash loses '
                            'at most this much.', low=0.0, low_open=True),
}


def _time(duration) -> QosTime:
    ns = duration.nanoseconds
    return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)


def offered_qos(profile: QoSProfile) -> Qos:
    """A publisher's QoS profile as rosbag2's metadata stores it."""
    return Qos(QosHistory(int(profile.history)), profile.depth,
               QosReliability(int(profile.reliability)), QosDurability(int(profile.durability)),
               _time(profile.deadline), _time(profile.lifespan),
               QosLiveliness(int(profile.liveliness)),
               _time(profile.liveliness_lease_duration),
               profile.avoid_ros_namespace_conventions)


def recording_qos(offered: list[QoSProfile]) -> QoSProfile:
    """The subscription that matches every publisher and keeps what they keep (as rosbag2).

    Best effort if any publisher is (a reliable subscription would not match it), else
    reliable; transient-local only if every publisher is (it would not match a volatile one).
    """
    best_effort = any(p.reliability == ReliabilityPolicy.BEST_EFFORT for p in offered)
    latched = bool(offered) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class BagRecorder(Node):
    """Record topics to a bag as they appear."""

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_record', **kwargs)
        p = declare_params(self, PARAMS)
        if not p['output']:
            raise ParamError("parameter output is required: the new bag's folder, e.g. "
                             '-p output:=results/my_run')
        if not p['topics']:
            raise ParamError('parameter topics: got []; allowed: one topic name or more')
        self.params = p
        self.writer = BagWriter(p['output'], p['storage'], compression=p['compression'])
        self._pending = [self.resolve_topic_name(t) for t in p['topics']]
        self._trial_topic = self.resolve_topic_name('dock/trial')
        self._raw_subscriptions = []
        self._start = self.get_clock().now()
        self.create_timer(0.2, self._on_discovery)
        self.create_timer(p['flush_period_s'], self.writer.flush,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'recording {self._pending} to {p["output"]}, on disk every '
                               f'{p["flush_period_s"]:g} s')

    def _on_discovery(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            if topic not in types:
                continue
            msgtype = types[topic][0]
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            if topic == self._trial_topic:
                qos, offered = TRIAL_QOS, offered or [TRIAL_QOS]
            elif offered:
                qos = recording_qos(offered)
            else:
                continue  # only a subscriber made the topic known: wait for its publishers
            self.writer.add_topic(topic, msgtype, [offered_qos(q) for q in offered])
            self._raw_subscriptions.append(self.create_subscription(
                message_class(msgtype), topic, self._writer_for(topic), qos, raw=True))
            self._pending.remove(topic)
            self.get_logger().info(
                f'recording {topic} ({msgtype}, {qos.reliability.name.lower()}, '
                f'{qos.durability.name.lower()})')
        elapsed = (self.get_clock().now() - self._start).nanoseconds * 1e-9
        if self.params['duration_s'] > 0 and elapsed >= self.params['duration_s']:
            raise SystemExit(0)

    def _writer_for(self, topic: str):
        def write(data: bytes) -> None:
            self.writer.write(topic, self.get_clock().now().nanoseconds, data)
        return write

    def on_exit(self) -> None:
        """Finish the bag and report what it holds."""
        self.writer.close()
        self.get_logger().info(f'wrote {self.params["output"]}: {self.writer.counts}')


def main(args=None) -> None:
    run_node(BagRecorder, args, name='bag_record', refusals=(BagError,))


if __name__ == '__main__':
    main()
