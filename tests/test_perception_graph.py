"""perception_node in the graph: fed by sim_node, and by camera_node playing a video file."""

from __future__ import annotations

import math
import pathlib

import cv2
import numpy as np
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS

from dock_perception.camera_info_yaml import write_camera_info_yaml
from dock_perception.camera_model import CameraModel
from dock_sim.camera import CameraModel as SimCamera
from dock_sim.render import Renderer, Scene
from dock_sim.world import state_of
from graph_harness import Graph

# The accuracy targets of docs/perception.md: median 2 %, and 5 % for the worst of a few frames.
DISTANCE_MEDIAN_TOLERANCE = 0.02
DISTANCE_TOLERANCE = 0.05


def _stamp(msg: DockObservation) -> tuple[int, int]:
    return msg.header.stamp.sec, msg.header.stamp.nanosec


def test_observations_match_the_simulator_ground_truth(graph: Graph) -> None:
    """Over fresh random starts each visible truth is detected: alpha within the targets."""
    graph.start('dock_sim', 'sim_node', params={'real_time_factor': 2.0, 'seed': 11})
    graph.start('dock_perception', 'perception_node', params={'use_sim_time': True})
    graph.wait_for_topics(['sim/ground_truth', 'dock/observation'], timeout_s=20.0)
    truths: dict[tuple[int, int], DockObservation] = {}
    seen: dict[tuple[int, int], DockObservation] = {}
    graph.node.create_subscription(DockObservation, 'sim/ground_truth',
                                   lambda m: truths.setdefault(_stamp(m), m), 50)
    graph.node.create_subscription(DockObservation, 'dock/observation',
                                   lambda m: seen.setdefault(_stamp(m), m), 50)
    trial = graph.publisher('dock/trial', TrialEvent, qos=TRIAL_QOS)
    for attempt in range(8):
        trial.publish(TrialEvent(trial=attempt + 1, outcome=TrialEvent.OUTCOME_TIMED_OUT))
        graph.spin_for(0.6)
    pairs = [(truths[s], seen[s]) for s in seen if s in truths and truths[s].visible]
    assert len(pairs) >= 20, graph.logs()
    assert all(obs.visible for _, obs in pairs)
    alpha_err = [abs(math.degrees(obs.alpha - truth.alpha)) for truth, obs in pairs]
    distance_err = [abs(obs.distance / truth.distance - 1) for truth, obs in pairs]
    assert len({round(t.distance, 2) for t, _ in pairs}) >= 4  # several starts, not one pose
    assert np.median(alpha_err) <= 0.5 and max(alpha_err) <= 1.5, alpha_err
    assert np.median(distance_err) <= DISTANCE_MEDIAN_TOLERANCE, distance_err
    assert max(distance_err) <= DISTANCE_TOLERANCE, distance_err


def _write_video(path: pathlib.Path, poses: list[np.ndarray], repeats: int) -> None:
    renderer = Renderer(SimCamera(), Scene(), np.random.default_rng(0))
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'FFV1'), 10, (640, 480))
    for pose in poses:
        for _ in range(repeats):
            writer.write(renderer.render(pose))
    writer.release()


def test_camera_node_video_file_to_perception(graph: Graph, tmp_path: pathlib.Path) -> None:
    """camera_node plays dock_sim frames from a file; perception_node measures each pose."""
    poses = [np.array([1.2, 0.0, math.pi]), np.array([1.5, 0.6, math.pi - 0.6]),
             np.array([0.8, -0.4, math.pi + 0.9])]
    truths = [tuple(float(v) for v in state_of(*p)) for p in poses]
    video, info = tmp_path / 'dock.avi', tmp_path / 'camera.yaml'
    _write_video(video, poses, repeats=4)
    sim = SimCamera()
    write_camera_info_yaml(info, CameraModel(sim.width, sim.height, sim.k,
                                             np.array(sim.distortion), 'equidistant'))
    graph.start('dock_perception', 'camera_node', params={
        'source': str(video), 'rate_hz': 20.0, 'camera_info_url': f'file://{info}'})
    graph.start('dock_perception', 'perception_node')
    graph.wait_for_topics(['camera/image_raw', 'dock/observation'], timeout_s=20.0)
    observations = graph.collect('dock/observation', DockObservation, 24, timeout_s=20.0)
    assert all(o.visible and not o.partial for o in observations), graph.logs()
    matched = set()
    for o in observations:
        errors = [abs(o.alpha - a) + abs(o.distance / d - 1) for a, d in truths]
        best = int(np.argmin(errors))
        assert abs(math.degrees(o.alpha - truths[best][0])) < 1.0
        assert abs(o.distance / truths[best][1] - 1) < DISTANCE_TOLERANCE
        matched.add(best)
    assert matched == {0, 1, 2}
