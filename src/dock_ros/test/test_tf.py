"""dock_ros.tf: the TransformStamped it builds, and how it sends with what is installed."""

from __future__ import annotations

import math
from typing import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.time import Time

from dock_ros import tf


@pytest.fixture
def node() -> Iterator[Node]:
    """A node in a context of its own."""
    context = Context()
    rclpy.init(context=context)
    n = Node('tf_test', context=context)
    try:
        yield n
    finally:
        n.destroy_node()
        rclpy.shutdown(context=context)


def test_transform_stamped_carries_frames_and_numbers() -> None:
    """Parent, child, translation and rotation land in their fields, as floats."""
    half = math.sqrt(0.5)
    msg = tf.transform_stamped(Time(seconds=3).to_msg(), 'odom',
                               'base_footprint', (1, 2.5, 0), (0, 0, half, half))
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_footprint')
    assert msg.header.stamp.sec == 3
    t, r = msg.transform.translation, msg.transform.rotation
    assert (t.x, t.y, t.z) == (1.0, 2.5, 0.0)
    assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, half, half)


def test_sender_uses_what_is_installed(node: Node) -> None:
    """tf2_ros first, else a TFMessage publisher on /tf, else nothing (and it says which)."""
    sender = tf.TfSender(node, 'odom -> base_footprint')
    if tf.TransformBroadcaster is not None:
        assert sender.via == 'tf2_ros'
    elif tf.TFMessage is not None:
        assert sender.via == 'tf2_msgs'
        assert node.count_publishers('/tf') == 1
    else:
        assert sender.via is None
        assert node.count_publishers('/tf') == 0
    sender.send([tf.transform_stamped(node.get_clock().now().to_msg(), 'odom',
                                      'base_footprint', (0, 0, 0), (0, 0, 0, 1))])
