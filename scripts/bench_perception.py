"""Benchmark dock_perception on dock_sim's renders: accuracy, detection, false alarms, speed.

Accuracy: a grid over the whole state space (alpha -80..80 deg every 10, distance 0.2..3.0 m
every 0.2, the robot 0, +-20 or +-40 deg off the wall's normal), rendered with dock_sim's
default noise and lighting; errors of the geometric estimator and of the paper's (Eq. 14,
linear and inverse-size interpolation, calibrated on renders at 1 m and 2 m) against the true
state, over the frames where the whole square is in the picture. False detections: frames with
dock_sim's distractors and no square. Speed: detection + estimation per frame on one core, and
OpenCV's ArUco detector on the same frames (wall time, and the thread's CPU time, which other
processes on a busy machine do not inflate). Prints Markdown tables, writes
results/bench/perception.json.
"""

from __future__ import annotations

import argparse
import math
import time

import cv2
import numpy as np

from benchlib import table, write
from dock_perception.calibrate import measure
from dock_perception.camera_model import camera_from_info, CameraModel
from dock_perception.estimators import GeometricEstimator, PaperCalibration, PaperEstimator
from dock_perception.square_detector import SquareDetector
from dock_sim.camera import CameraModel as SimCamera
from dock_sim.render import Renderer, Scene
from dock_sim.world import state_of

ALPHAS_DEG = np.arange(-80, 81, 10)
DISTANCES_M = np.round(np.arange(0.2, 3.01, 0.2), 2)
POSITIONS_DEG = (-40, -20, 0, 20, 40)


def edge_offsets(renderer: Renderer) -> dict[str, float]:
    """How far outside the model's outline the renderer draws the square's edges, pixels.

    Straight ahead at 1 m, without noise: each edge's position from the pixel coverage of the
    row or column through the square's centre, against the model's projection of its midpoint.
    """
    pose = pose_of(0, 1.0, 0)
    image = renderer.render(pose).astype(np.float64)
    score = image[..., 2] - image[..., 0]
    cam = renderer.camera
    h = renderer.scene.square_size_m / 2
    z = renderer.scene.square_height_m
    mid = cam.project(cam.world_to_optical(pose, np.array(
        [[0, -h, z], [0, h, z], [0, 0, z + h], [0, 0, z - h]])))
    row, col = int(round(cam.cy)), int(round(cam.cx))
    wall = np.median(score[row, int(mid[0, 0]) - 30:int(mid[0, 0]) - 5])
    orange = np.median(score[row, int(mid[0, 0]) + 5:int(mid[1, 0]) - 5])

    def covered(line: np.ndarray, start: int, stop: int) -> float:
        return float(np.clip((line[start:stop] - wall) / (orange - wall), 0, 1).sum())

    width = covered(score[row], int(mid[0, 0]) - 6, int(mid[1, 0]) + 7)
    height = covered(score[:, col], int(mid[2, 1]) - 6, int(mid[3, 1]) + 7)
    return {'width_excess_px': width - (mid[1, 0] - mid[0, 0]),
            'height_excess_px': height - (mid[3, 1] - mid[2, 1])}


def pose_of(alpha_deg: float, distance_m: float, position_deg: float) -> np.ndarray:
    """The robot pose that sees the square at (alpha, distance) from position_deg off normal."""
    p = math.radians(position_deg)
    x, y = distance_m * math.cos(p), distance_m * math.sin(p)
    return np.array([x, y, math.atan2(-y, -x) - math.radians(alpha_deg)])


def calibrate_paper(renderer: Renderer, camera: CameraModel) -> PaperCalibration:
    """The paper's calibration: the square's rows and columns at 1 m and 2 m, straight ahead."""
    near = measure([renderer.render(pose_of(0, 1.0, 0)) for _ in range(5)], camera)
    far = measure([renderer.render(pose_of(0, 2.0, 0)) for _ in range(5)], camera)
    return PaperCalibration(near[0], near[1], far[0], far[1])


def summary(alpha_err_deg: list[float], dist_err: list[float]) -> dict[str, float]:
    """Median and 95th percentile of |alpha error| (deg) and |relative distance error| (%)."""
    a = np.abs(np.array(alpha_err_deg))
    d = np.abs(np.array(dist_err)) * 100
    d = d[np.isfinite(d)]
    return {'alpha_median_deg': float(np.median(a)), 'alpha_p95_deg': float(np.percentile(a, 95)),
            'distance_median_pct': float(np.median(d)),
            'distance_p95_pct': float(np.percentile(d, 95))}


def accuracy(scene: Scene, seed: int) -> dict:
    """Run the grid; return detection counts and per-estimator error summaries."""
    sim = SimCamera()
    camera = camera_from_info(sim.camera_info())
    renderer = Renderer(sim, scene, np.random.default_rng(seed))
    detector = SquareDetector(camera=camera)
    geometric = GeometricEstimator(camera, scene.square_size_m, sim.forward_m)
    calibration = calibrate_paper(renderer, camera)
    papers = {name: PaperEstimator(calibration, name) for name in ('linear', 'inverse')}
    errors: dict[str, tuple[list, list]] = {k: ([], []) for k in ('geometric', 'paper_linear',
                                                                   'paper_inverse')}
    in_view = detected = partial_seen = partial_frames = 0
    times, frames = [], []
    for alpha in ALPHAS_DEG:
        for distance in DISTANCES_M:
            for position in POSITIONS_DEG:
                pose = pose_of(alpha, distance, position)
                true_alpha, true_distance = (float(v) for v in state_of(*pose))
                image = renderer.render(pose)
                start = time.perf_counter()
                detection = detector.detect(image)
                estimate = geometric.estimate(detection) if detection is not None else None
                times.append(time.perf_counter() - start)
                if not renderer.square_in_view(pose):
                    if detection is not None:
                        partial_seen += detection.partial
                        partial_frames += 1
                    continue
                in_view += 1
                if len(frames) < 300:
                    frames.append(image)
                if detection is None or detection.partial or estimate is None:
                    continue
                detected += 1
                candidates = {'geometric': estimate, 'paper_linear': papers['linear'].estimate(
                    detection), 'paper_inverse': papers['inverse'].estimate(detection)}
                for name, e in candidates.items():
                    errors[name][0].append(math.degrees(e.alpha_rad - true_alpha))
                    errors[name][1].append((e.distance_m - true_distance) / true_distance)
    return {'frames': len(times), 'in_view': in_view, 'detected': detected,
            'detection_rate': detected / max(in_view, 1),
            'out_of_view_detections': partial_frames, 'of_which_partial': partial_seen,
            'calibration': calibration.__dict__,
            'estimators': {k: summary(*v) for k, v in errors.items()},
            'median_ms_all_frames': 1e3 * float(np.median(times)), '_frames': frames}


def partial_accuracy(seed: int) -> dict:
    """Squares cut by the image's side: how many are reported partial, and their errors.

    Poses just past the field's edge (alpha 85..110 deg either side, 0.6..3.0 m) where at
    least a third of the square's outline is in the picture.
    """
    sim = SimCamera()
    camera = camera_from_info(sim.camera_info())
    renderer = Renderer(sim, Scene(), np.random.default_rng(seed))
    detector = SquareDetector(camera=camera)
    geometric = GeometricEstimator(camera, renderer.scene.square_size_m, sim.forward_m)
    frames = reported = 0
    alpha_err, dist_err = [], []
    for alpha in np.concatenate([np.arange(-110, -84, 5), np.arange(85, 111, 5)]):
        for distance in DISTANCES_M[DISTANCES_M >= 0.6]:
            for position in (-20, 0, 20):
                pose = pose_of(alpha, distance, position)
                points = sim.world_to_optical(pose, renderer.square_outline)
                px = sim.project(points)
                seen = ((px[:, 0] >= 0) & (px[:, 0] <= sim.width - 1) & (px[:, 1] >= 0)
                        & (px[:, 1] <= sim.height - 1)
                        & (np.degrees(sim.field_angle(points)) <= renderer.scene.max_field_deg))
                if renderer.square_in_view(pose) or seen.mean() < 1 / 3:
                    continue
                frames += 1
                detection = detector.detect(renderer.render(pose))
                if detection is None or not detection.partial:
                    continue
                estimate = geometric.estimate(detection)
                if estimate is None:
                    continue
                reported += 1
                true_alpha, true_distance = (float(v) for v in state_of(*pose))
                alpha_err.append(math.degrees(estimate.alpha_rad - true_alpha))
                dist_err.append((estimate.distance_m - true_distance) / true_distance)
    return {'frames': frames, 'reported_partial': reported,
            'geometric': summary(alpha_err, dist_err) if alpha_err else None}


def false_detections(seed: int, count: int = 2000) -> dict:
    """Detections on frames with the distractors and without the square."""
    sim = SimCamera()
    renderer = Renderer(sim, Scene(distractors=True, square=False), np.random.default_rng(seed))
    detector = SquareDetector(camera=camera_from_info(sim.camera_info()))
    rng = np.random.default_rng(seed + 1)
    false = 0
    for _ in range(count):
        pose = pose_of(rng.uniform(-60, 60), rng.uniform(0.4, 3.0), rng.uniform(-40, 40))
        false += detector.detect(renderer.render(pose)) is not None
    return {'frames': count, 'false_detections': false, 'rate': false / count}


def speed(frames: list[np.ndarray]) -> dict:
    """Median ms per frame: our detection + estimation vs cv2.aruco on the same frames."""
    sim = SimCamera()
    camera = camera_from_info(sim.camera_info())
    detector = SquareDetector(camera=camera)
    geometric = GeometricEstimator(camera)
    aruco = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50),
                                    cv2.aruco.DetectorParameters())

    def ours(image: np.ndarray) -> None:
        detection = detector.detect(image)
        if detection is not None:
            geometric.estimate(detection)

    results = {}
    for name, fn in (('dock_perception', ours), ('aruco', aruco.detectMarkers)):
        for image in frames[:20]:
            fn(image)
        wall, cpu = [], []
        for _ in range(3):
            for image in frames:
                start, start_cpu = time.perf_counter(), time.thread_time()
                fn(image)
                cpu.append(time.thread_time() - start_cpu)
                wall.append(time.perf_counter() - start)
        results[name] = {'median_ms': 1e3 * float(np.median(wall)),
                         'p95_ms': 1e3 * float(np.percentile(wall, 95)),
                         'cpu_median_ms': 1e3 * float(np.median(cpu))}
    return results


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split('\n\n')[0]).parse_args()  # --help
    cv2.setNumThreads(1)
    runs = {'noise': accuracy(Scene(), seed=0),
            'noise_blur_distractors': accuracy(Scene(distractors=True, blur_sigma=1.0), seed=1)}
    frames = runs['noise'].pop('_frames')
    for run in runs.values():
        run.pop('_frames', None)
    false = false_detections(seed=2)
    timing = speed(frames)
    quiet = Scene(noise_std=0.0, lighting=(1.0, 1.0))
    offsets = {'dock_sim': edge_offsets(Renderer(SimCamera(), quiet, np.random.default_rng(0)))}
    targets = {'alpha_median_deg': '<= 0.5', 'alpha_p95_deg': '<= 1.5',
               'distance_median_pct': '<= 2', 'distance_p95_pct': '<= 5'}
    labels = {'noise': 'dock_sim, noise', 'noise_blur_distractors':
              'dock_sim, noise, blur 1 px, distractors'}
    rows = [[labels[label], name] + [s[k] for k in targets]
            for label, run in runs.items() for name, s in run['estimators'].items()]
    noisy = runs['noise']
    print(table(f'Accuracy over the state-space grid ({noisy["detected"]} frames with the '
                'whole square)',
                ['renderer, scene', 'estimator', '|alpha err| median deg', 'p95 deg',
                 '|dist err| median %', 'p95 %'],
                rows + [['target', 'geometric'] + list(targets.values())]))
    print(table('Where the renderer paints the square (straight ahead at 1 m, no noise)',
                ['renderer', 'width drawn minus model, px', 'height drawn minus model, px'],
                [[name, o['width_excess_px'], o['height_excess_px']]
                 for name, o in offsets.items()]))
    cut = partial_accuracy(seed=3)
    print(table('Squares cut by the image side, a third or more in the picture (dock_sim, '
                'noise): geometric estimator',
                ['frames', 'reported partial', '|alpha err| median deg', 'p95 deg',
                 '|dist err| median %', 'p95 %'],
                [[cut['frames'], cut['reported_partial']]
                 + [cut['geometric'][k] if cut['geometric'] else 'n/a' for k in targets]]))
    print(table('Detection and false detections', ['measure', 'value', 'target'], [
        [f'detected / whole square in picture ({labels[label]})',
         f'{run["detected"]}/{run["in_view"]} = {run["detection_rate"]:.4f}', '>= 0.99']
        for label, run in runs.items()] + [
        ['false detections, distractors and no square',
         f'{false["false_detections"]}/{false["frames"]} = {false["rate"]:.4f}', '<= 0.001'],
    ]))
    print(table(f'Speed per 640x480 frame, one core ({len(frames)} frames x 3)',
                ['detector', 'median ms', 'p95 ms', 'CPU median ms', 'target'], [
                    ['dock_perception detect + geometric estimate',
                     *timing['dock_perception'].values(), '<= 2 ms median'],
                    ['cv2.aruco.ArucoDetector.detectMarkers (DICT_4X4_50)',
                     *timing['aruco'].values(), ''],
                ]))
    path = write('perception', {**runs, 'partial': cut, 'edge_offsets': offsets,
                                'false_detections': false, 'speed': timing})
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
