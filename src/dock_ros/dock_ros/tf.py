"""Broadcasting TF from a node, with whatever this install has.

`TfSender` sends `geometry_msgs/TransformStamped`s on `/tf`: through tf2_ros's
TransformBroadcaster where tf2_ros is installed (a full ROS install); else, where only the
message package tf2_msgs is, as the `tf2_msgs/TFMessage` on `/tf` such a broadcaster would
publish (same topic, type and QoS); else it says once, at start, that TF is not broadcast and
sends nothing (ROS 2 Jazzy's PyPI wheels carry neither package). The transform's numbers come
from the caller (a pure function such as `roomba_driver.kinematics.odom_transform`).
"""

from __future__ import annotations

from typing import Any, Sequence

from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile

try:
    from tf2_ros import TransformBroadcaster
except ImportError:
    TransformBroadcaster = None
try:
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

__all__ = ['TfSender', 'transform_stamped']

TF_QOS = QoSProfile(depth=100)
"""The QoS of `/tf` (tf2_ros's TransformBroadcaster default: reliable, volatile, depth 100)."""


def transform_stamped(stamp: Any, parent: str, child: str,
                      translation: Sequence[float],
                      rotation: Sequence[float]) -> TransformStamped:
    """A TransformStamped of child in parent: translation (x, y, z), rotation (x, y, z, w)."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = (float(v) for v in translation)
    r.x, r.y, r.z, r.w = (float(v) for v in rotation)
    return msg


class TfSender:
    """Send transforms on `/tf` by the best means installed; `via` says which (None: none)."""

    def __init__(self, node: Node, what: str) -> None:
        """Prepare to send for node; `what` names the transform for the one log line."""
        self._broadcaster = None
        self._publisher = None
        if TransformBroadcaster is not None:
            self._broadcaster = TransformBroadcaster(node)
            self.via = 'tf2_ros'
        elif TFMessage is not None:
            self._publisher = node.create_publisher(TFMessage, '/tf', TF_QOS)
            self.via = 'tf2_msgs'
        else:
            self.via = None
            node.get_logger().warning(
                f'TF {what} is not broadcast: neither tf2_ros nor tf2_msgs is installed')
            return
        node.get_logger().info(f'broadcasting TF {what} on /tf through {self.via}')

    def send(self, transforms: Sequence[TransformStamped]) -> None:
        """Send these transforms (nothing when neither tf2_ros nor tf2_msgs is installed)."""
        if self._broadcaster is not None:
            self._broadcaster.sendTransform(list(transforms))
        elif self._publisher is not None:
            self._publisher.publish(TFMessage(transforms=list(transforms)))
