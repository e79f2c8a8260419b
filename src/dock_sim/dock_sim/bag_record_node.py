"""bag_record: record topics of the graph to a rosbag2 (MCAP or sqlite3), byte for byte.

Subscribes to each listed topic as raw CDR once a publisher appears, with the publishers'
reliability (a best-effort camera is recorded best-effort), and writes each message with its
receive time on the node's clock (sim time under use_sim_time:=true). The bag is finished on
Ctrl-C, SIGTERM or after `duration_s`.
"""

from __future__ import annotations

import dataclasses

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from dock_sim.bags import BagWriter
from dock_sim.ros_conversions import message_class

DEFAULT_TOPICS = ['camera/image_raw', 'camera/camera_info', 'sim/ground_truth',
                  'dock/observation', 'dock/trial', 'cmd_vel']


@dataclasses.dataclass(frozen=True)
class RecordParams:
    """bag_record's parameters, read once at start."""

    topics: list[str]
    output: str
    storage: str
    compression: str
    duration_s: float


class BagRecorder(Node):
    """Record topics to a bag as they appear."""

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_record', **kwargs)
        describe = {
            'topics': (DEFAULT_TOPICS, 'Topics to record (relative names resolve in the '
                                       "node's namespace)."),
            'output': ('bag', 'Path of the new bag folder; it must not exist.'),
            'storage': ('mcap', 'Storage plugin: mcap or sqlite3.'),
            'compression': ('none', 'none, or zstd: each message compressed (message mode).'),
            'duration_s': (0.0, "Stop after this long on the node's clock (0: until Ctrl-C)."),
        }
        for name, (default, description) in describe.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=description))
        self.params = RecordParams(**{n: self.get_parameter(n).value for n in describe})
        self.writer = BagWriter(self.params.output, self.params.storage,
                                compression=self.params.compression)
        self._pending = [self.resolve_topic_name(t) for t in self.params.topics]
        self._raw_subscriptions = []
        self._start = self.get_clock().now()
        self.create_timer(0.2, self._on_discovery)
        self.get_logger().info(f'recording {self._pending} to {self.params.output}')

    def _on_discovery(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            if topic not in types:
                continue
            msgtype = types[topic][0]
            publishers = self.get_publishers_info_by_topic(topic)
            best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                              for p in publishers)
            qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT
                             if best_effort else ReliabilityPolicy.RELIABLE)
            self.writer.add_topic(topic, msgtype)
            self._raw_subscriptions.append(self.create_subscription(
                message_class(msgtype), topic, self._writer_for(topic), qos, raw=True))
            self._pending.remove(topic)
            self.get_logger().info(f'recording {topic} ({msgtype})')
        elapsed = (self.get_clock().now() - self._start).nanoseconds * 1e-9
        if self.params.duration_s > 0 and elapsed >= self.params.duration_s:
            raise SystemExit(0)

    def _writer_for(self, topic: str):
        def write(data: bytes) -> None:
            self.writer.write(topic, self.get_clock().now().nanoseconds, data)
        return write

    def close(self) -> None:
        """Finish the bag and report what it holds."""
        self.writer.close()
        self.get_logger().info(f'wrote {self.params.output}: {self.writer.counts}')


def main(args=None) -> None:
    rclpy.init(args=args)
    node = BagRecorder()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException, SystemExit):
        pass
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
