"""perception_node in the graph: fed by sim_node, and by camera_node playing a video file.

The video files are dock_sim's fisheye renders, and plumb_bob frames drawn here with OpenCV's
projection, each with its camera model as camera_node's camera_info_url.
"""

from __future__ import annotations

import math
import pathlib

import cv2
import numpy as np
from dock_interfaces.msg import DockObservation, TrialEvent
from dock_ros.qos import TRIAL_QOS
from dock_task.robot import ROBOT
from rclpy.qos import ReliabilityPolicy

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
    # Not sim.launch.xml: without its learner, so the starts are the ones this test asks for.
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


# A USB camera as camera_calibration describes one: pinhole with plumb_bob barrel distortion.
PLUMB_BOB = CameraModel(640, 480, np.array([[380.0, 0.0, 322.0], [0.0, 378.0, 236.0],
                                            [0.0, 0.0, 1.0]]),
                        np.array([-0.25, 0.07, 0.001, -0.001, -0.01]), 'plumb_bob')


def _render_plumb_bob(pose: np.ndarray, supersample: int = 4) -> np.ndarray:
    """The orange square on a light wall seen from pose through PLUMB_BOB, by OpenCV projection.

    The square's outline (dense, so its distorted edges curve as they should) goes into the
    camera's optical frame and through cv2.projectPoints, and is filled on a supersampled image.
    """
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    half, height = 0.10, ROBOT.camera_height_m
    t = np.linspace(0.0, 1.0, 60, endpoint=False)[:, None]
    corners = [(half, half), (-half, half), (-half, -half), (half, -half)]
    wall = np.vstack([np.hstack([np.zeros_like(t), a[0] + t * (b[0] - a[0]),
                                 height + a[1] + t * (b[1] - a[1])])
                      for a, b in zip(corners, corners[1:] + corners[:1])])
    d = wall - np.array([x + ROBOT.camera_forward_m * c, y + ROBOT.camera_forward_m * s, height])
    optical = np.column_stack([d[:, 0] * s - d[:, 1] * c, -d[:, 2], d[:, 0] * c + d[:, 1] * s])
    pixels = PLUMB_BOB.project(optical)
    f = supersample
    image = np.empty((480 * f, 640 * f, 3), np.uint8)
    image[:] = (196, 204, 210)
    fine = np.round(((pixels + 0.5) * f - 0.5) * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(image, [fine], (0, 120, 255), cv2.LINE_8, shift=4)
    return cv2.resize(image, (640, 480), interpolation=cv2.INTER_AREA)


def test_plumb_bob_camera_through_the_whole_path(graph: Graph, tmp_path: pathlib.Path) -> None:
    """A calibrated plumb_bob camera: camera_node -> perception_node -> dock/observation.

    camera_node plays frames rendered through the plumb_bob model, with that model as its
    camera_info_url, publishing reliable (REP-2003); perception_node undistorts with it (the
    path that crashed on OpenCV 4.6) and measures each pose within the accuracy targets.
    """
    # alpha 0, +0.3 and -0.35 rad: inside the pinhole's field of view (40 degrees each side).
    poses = [np.array([x, y, math.atan2(-y, -x) - alpha])
             for x, y, alpha in ((1.2, 0.0, 0.0), (1.5, 0.5, 0.3), (0.9, -0.3, -0.35))]
    truths = [tuple(float(v) for v in state_of(*p)) for p in poses]
    video, info = tmp_path / 'usb.avi', tmp_path / 'usb.yaml'
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*'FFV1'), 10, (640, 480))
    for pose in poses:
        frame = _render_plumb_bob(pose)
        for _ in range(4):
            writer.write(frame)
    writer.release()
    write_camera_info_yaml(info, PLUMB_BOB, 'usb_camera')
    # A namespace of its own: only this test's nodes are on these topics.
    ns = '/plumb_bob_usb'
    graph.start('dock_perception', 'camera_node', '--ros-args', '-r', f'__ns:={ns}', params={
        'source': str(video), 'rate_hz': 20.0, 'camera_info_url': f'file://{info}'})
    graph.start('dock_perception', 'perception_node', '--ros-args', '-r', f'__ns:={ns}')
    graph.wait_for_topics([f'{ns}/camera/image_raw', f'{ns}/dock/observation'], timeout_s=60.0)
    offered = {i.qos_profile.reliability for t in ('camera/image_raw', 'camera/camera_info')
               for i in graph.node.get_publishers_info_by_topic(f'{ns}/{t}')}
    assert offered == {ReliabilityPolicy.RELIABLE}
    observations = graph.collect(f'{ns}/dock/observation', DockObservation, 24, timeout_s=30.0)
    assert all(o.visible and not o.partial for o in observations), graph.logs()
    assert {o.header.frame_id for o in observations} == {'base_link'}
    matched = set()
    for o in observations:
        errors = [abs(o.alpha - a) + abs(o.distance / d - 1) for a, d in truths]
        best = int(np.argmin(errors))
        assert abs(math.degrees(o.alpha - truths[best][0])) < 1.0, (o, truths[best])
        assert abs(o.distance / truths[best][1] - 1) < DISTANCE_TOLERANCE, (o, truths[best])
        matched.add(best)
    assert matched == {0, 1, 2}
    assert graph.processes[1].poll() is None, graph.logs()  # perception_node still running
