"""Benchmark dock_perception on dock_sim's renders: accuracy, detection, false alarms, speed.

Accuracy: a grid over the whole state space (alpha -80..80 deg every 10, distance 0.2..3.0 m
every 0.2, the robot 0, +-20 or +-40 deg off the wall's normal), rendered with dock_sim's
default noise and lighting; errors of the geometric estimator and of the paper's (Eq. 14,
linear and inverse-size interpolation, calibrated on renders at 1 m and 2 m) against the true
state, over the frames where the whole square is in the picture. False detections: frames with
dock_sim's distractors and no square. Speed: detection + estimation per frame on one core, and
OpenCV's ArUco detector on the same frames. Prints Markdown tables, writes
results/bench/perception.json.
"""

from __future__ import annotations

import math
import time

import cv2
import numpy as np

from benchlib import table, write
from dock_perception.calibrate import measure
from dock_perception.camera_model import CameraModel
from dock_perception.estimators import GeometricEstimator, PaperCalibration, PaperEstimator
from dock_perception.square_detector import SquareDetector
from dock_sim.camera import CameraModel as SimCamera
from dock_sim.render import Renderer, Scene
from dock_sim.world import state_of

ALPHAS_DEG = np.arange(-80, 81, 10)
DISTANCES_M = np.round(np.arange(0.2, 3.01, 0.2), 2)
POSITIONS_DEG = (-40, -20, 0, 20, 40)


def pose_of(alpha_deg: float, distance_m: float, position_deg: float) -> np.ndarray:
    """The robot pose that sees the square at (alpha, distance) from position_deg off normal."""
    p = math.radians(position_deg)
    x, y = distance_m * math.cos(p), distance_m * math.sin(p)
    return np.array([x, y, math.atan2(-y, -x) - math.radians(alpha_deg)])


def camera_of(sim: SimCamera) -> CameraModel:
    """dock_perception's model of dock_sim's camera, as its CameraInfo describes it."""
    info = sim.camera_info()
    return CameraModel(info['width'], info['height'], np.reshape(info['k'], (3, 3)),
                       np.asarray(info['d']), info['distortion_model'])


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
    camera = camera_of(sim)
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


def false_detections(seed: int, count: int = 1000) -> dict:
    """Detections on frames with the distractors and without the square."""
    sim = SimCamera()
    renderer = Renderer(sim, Scene(distractors=True, square_height_m=50.0),
                        np.random.default_rng(seed))
    detector = SquareDetector(camera=camera_of(sim))
    rng = np.random.default_rng(seed + 1)
    false = 0
    for _ in range(count):
        pose = pose_of(rng.uniform(-60, 60), rng.uniform(0.4, 3.0), rng.uniform(-40, 40))
        false += detector.detect(renderer.render(pose)) is not None
    return {'frames': count, 'false_detections': false, 'rate': false / count}


def speed(frames: list[np.ndarray]) -> dict:
    """Median ms per frame: our detection + estimation vs cv2.aruco on the same frames."""
    sim = SimCamera()
    camera = camera_of(sim)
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
        times = []
        for _ in range(3):
            for image in frames:
                start = time.perf_counter()
                fn(image)
                times.append(time.perf_counter() - start)
        results[name] = {'median_ms': 1e3 * float(np.median(times)),
                         'p95_ms': 1e3 * float(np.percentile(times, 95))}
    return results


def main() -> None:
    cv2.setNumThreads(1)
    noisy = accuracy(Scene(), seed=0)
    hard = accuracy(Scene(distractors=True, blur_sigma=1.0), seed=1)
    frames = noisy.pop('_frames')
    hard.pop('_frames')
    false = false_detections(seed=2)
    timing = speed(frames)
    targets = {'alpha_median_deg': '<= 0.5', 'alpha_p95_deg': '<= 1.5',
               'distance_median_pct': '<= 2', 'distance_p95_pct': '<= 5'}
    rows = []
    for label, run in (('noise', noisy), ('noise, blur 1 px, distractors', hard)):
        for name, s in run['estimators'].items():
            rows.append([label, name] + [s[k] for k in targets])
    print(table(f'Accuracy over the state-space grid ({noisy["detected"]} frames with the '
                'whole square, noise on)',
                ['scene', 'estimator', '|alpha err| median deg', 'p95 deg',
                 '|dist err| median %', 'p95 %'],
                rows + [['target', 'geometric'] + list(targets.values())]))
    print(table('Detection and false detections', ['measure', 'value', 'target'], [
        ['detected / whole square in picture (noise)',
         f'{noisy["detected"]}/{noisy["in_view"]} = {noisy["detection_rate"]:.4f}', '>= 0.99'],
        ['the same with blur and distractors',
         f'{hard["detected"]}/{hard["in_view"]} = {hard["detection_rate"]:.4f}', '>= 0.99'],
        ['false detections, distractors and no square',
         f'{false["false_detections"]}/{false["frames"]} = {false["rate"]:.4f}', '<= 0.001'],
    ]))
    print(table(f'Speed per 640x480 frame, one core ({len(frames)} frames x 3)',
                ['detector', 'median ms', 'p95 ms', 'target'], [
                    ['dock_perception detect + geometric estimate',
                     timing['dock_perception']['median_ms'], timing['dock_perception']['p95_ms'],
                     '<= 2 ms median'],
                    ['cv2.aruco.ArucoDetector.detectMarkers (DICT_4X4_50)',
                     timing['aruco']['median_ms'], timing['aruco']['p95_ms'], ''],
                ]))
    path = write('perception', {'noise': noisy, 'noise_blur_distractors': hard,
                                'false_detections': false, 'speed': timing})
    print(f'wrote {path}')


if __name__ == '__main__':
    main()
