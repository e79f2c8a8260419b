"""A node of one's own in a graph's ROS domain, spun by hand: for tests, demos, benchmarks."""

from __future__ import annotations

import time
from typing import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

__all__ = ['Probe']


class Probe:
    """A node with its own context and executor in ROS domain `domain_id`."""

    def __init__(self, domain_id: int, name: str = 'probe', use_sim_time: bool = False) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        overrides = [Parameter('use_sim_time', value=True)] if use_sim_time else []
        self.node = Node(name, context=self.context, parameter_overrides=overrides)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, duration_s: float) -> None:
        """Deliver messages to the node's callbacks for a while."""
        deadline = time.monotonic() + duration_s
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def spin_until(self, condition: Callable[[], bool], timeout_s: float) -> bool:
        """Spin until condition() holds (True) or the timeout passes (False)."""
        deadline = time.monotonic() + timeout_s
        while not condition():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def close(self) -> None:
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
