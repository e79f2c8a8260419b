"""The QoS profiles of the graph's topics, so every publisher and subscriber agrees."""

from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile,
                       ReliabilityPolicy)

__all__ = ['LATCHED_QOS', 'SENSOR_PUB_QOS', 'SENSOR_SUB_QOS', 'TRIAL_QOS']

TRIAL_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""`dock/trial`: reliable and transient-local, the last 10 events kept for late joiners (a
restarted sim or learner, a recorder started after the trial began, `ros2 topic echo`)."""

SENSOR_PUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE)
"""What a sensor driver publishes with (REP-2003: reliable, so RViz's defaults see it)."""

SENSOR_SUB_QOS = qos_profile_sensor_data
"""What a consumer of sensor data subscribes with (REP-2003: best effort, matches either)."""

LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""A state that changes rarely (a hazard, docked): the newest value for every late joiner."""
