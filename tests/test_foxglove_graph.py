"""foxglove_node in the graph: a Foxglove WebSocket client sees the channels and their data.

sim_node, perception_node and foxglove_node run as processes; the test is the Foxglove app's
side: a WebSocket client on the `foxglove.sdk.v1` subprotocol that reads the advertised
channels, subscribes to every one and decodes what arrives (JSON channels as JSON, images as
JPEG, the scene by the entity ids its protobuf carries).
"""

from __future__ import annotations

import json
import math
import struct
import time

import cv2
import numpy as np
from dock_interfaces.msg import TrialEvent
from dock_ros.qos import TRIAL_QOS
from geometry_msgs.msg import Twist
from websockets.sync.client import connect

from dock_viz.foxglove_node import CHANNELS
from graph_harness import free_port, Graph, GraphError

SCHEMAS = {'/camera/image': 'foxglove.CompressedImage',
           '/dock/debug_image': 'foxglove.CompressedImage',
           '/camera/calibration': 'foxglove.CameraCalibration',
           '/dock/scene': 'foxglove.SceneUpdate'}


def _connect(graph: Graph, port: int, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            return connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1'],
                           max_size=None, open_timeout=2.0)
        except OSError:
            if time.monotonic() > deadline:
                raise GraphError(f'no Foxglove server on port {port}\n{graph.logs()}') from None
            graph.spin_for(0.3)


def test_foxglove_client_receives_every_channel(graph: Graph) -> None:
    """Every channel is advertised with its schema and delivers decodable messages."""
    port = free_port()
    # Not sim.launch.xml: this test publishes the trial and the commands, so no learner runs.
    graph.start('dock_sim', 'sim_node', params={'real_time_factor': 2.0, 'seed': 3})
    graph.start('dock_perception', 'perception_node', params={'use_sim_time': True})
    graph.start('dock_viz', 'foxglove_node', params={'use_sim_time': True, 'port': port})
    with _connect(graph, port) as ws:
        info = json.loads(ws.recv(timeout=10))
        assert info['op'] == 'serverInfo'
        channels: dict[str, dict] = {}
        while set(channels) != set(CHANNELS):
            message = json.loads(ws.recv(timeout=10))
            if message['op'] == 'advertise':
                channels.update({c['topic']: c for c in message['channels']})
        for topic, schema in SCHEMAS.items():
            assert channels[topic]['schemaName'] == schema
            assert channels[topic]['encoding'] == 'protobuf'
        for topic in set(CHANNELS) - set(SCHEMAS):
            assert channels[topic]['encoding'] == 'json', topic
        subscription = {i: topic for i, topic in enumerate(sorted(channels), start=1)}
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': i, 'channelId': channels[topic]['id']} for i, topic in subscription.items()]}))

        graph.wait_for_topics(['dock/observation', 'sim/ground_truth'], timeout_s=30.0)
        trial = graph.publisher('dock/trial', TrialEvent, qos=TRIAL_QOS, subscribers=2)
        cmd = graph.publisher('cmd_vel', Twist, subscribers=2)
        trial.publish(TrialEvent(trial=1, outcome=TrialEvent.OUTCOME_STARTED, learning=True))
        turn = Twist()
        turn.linear.x, turn.angular.z = 0.1, math.radians(5.0)
        received: dict[str, list[bytes]] = {topic: [] for topic in CHANNELS}

        def done() -> bool:
            scenes = received['/dock/scene']
            return all(received.values()) and any(b'robot' in s for s in scenes)

        deadline = time.monotonic() + 60.0
        while not done() and time.monotonic() < deadline:
            cmd.publish(turn)
            try:
                frame = ws.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, bytes) and frame[0] == 1:
                sub_id, = struct.unpack_from('<I', frame, 1)
                received[subscription[sub_id]].append(frame[13:])
        missing = [topic for topic, got in received.items() if not got]
        assert not missing, f'nothing received on {missing}\n{graph.logs()}'

    observation = json.loads(received['/dock/observation'][-1])
    assert set(observation) == {'visible', 'partial', 'alpha_deg', 'distance_m'}
    truth = [json.loads(m) for m in received['/sim/ground_truth']]
    assert all(0.0 < t['distance_m'] <= 5.0 for t in truth)
    assert any(json.loads(m)['outcome'] == 'started' for m in received['/dock/trial'])
    assert any(abs(json.loads(m)['turn_deg_s'] - 5.0) < 1e-6 for m in received['/cmd_vel'])
    for topic in ('/camera/image', '/dock/debug_image'):
        payload = received[topic][-1]
        start = payload.find(b'\xff\xd8\xff')
        assert start >= 0, f'{topic}: no JPEG in the message'
        image = cv2.imdecode(np.frombuffer(payload[start:], np.uint8), cv2.IMREAD_COLOR)
        assert image is not None and image.shape == (480, 640, 3), topic
    # The simulator's fisheye (ROS: equidistant) under Foxglove's name for it.
    calibration = received['/camera/calibration'][-1]
    assert b'kannala_brandt' in calibration and b'camera_optical_frame' in calibration
    scene = next(s for s in received['/dock/scene'] if b'robot' in s)
    for entity in (b'square', b'limits', b'paths', b'robot', b'trial 1 (learning)'):
        assert entity in scene, entity
