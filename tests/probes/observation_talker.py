"""Publish DockObservation messages with known values, as a separate process for graph tests.

Usage: observation_talker.py [--ignore-sigint] [--spawn-child]
  --ignore-sigint  keep running on Ctrl-C, so the harness must escalate to SIGTERM
  --spawn-child    start a child process, so the harness must stop the whole process group
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from dock_interfaces.msg import DockObservation


class ObservationTalker(Node):
    """Publish one observation every 20 ms whose values encode its sequence number."""

    def __init__(self) -> None:
        super().__init__('observation_talker')
        self._pub = self.create_publisher(DockObservation, 'dock/observation', 10)
        self._count = 0
        self.create_timer(0.02, self._on_timer)

    def _on_timer(self) -> None:
        msg = DockObservation()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = 'base_link'
        msg.visible = True
        msg.alpha = math.radians(self._count % 160 - 80)
        msg.distance = 0.01 * (self._count % 300)
        self._pub.publish(msg)
        self._count += 1


def main() -> None:
    if '--spawn-child' in sys.argv:
        subprocess.Popen(['sleep', '300'])
    rclpy.init(signal_handler_options=rclpy.SignalHandlerOptions.NO
               if '--ignore-sigint' in sys.argv else rclpy.SignalHandlerOptions.ALL)
    if '--ignore-sigint' in sys.argv:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    node = ObservationTalker()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
