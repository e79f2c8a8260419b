"""calibrate: the paper estimator's calibration from two views of the square, at 1 m and 2 m.

Section V.B: "We captured one image when the robot distance from the orange square was one
meter and we captured a second image when the robot distance was 2 meters. In both captured
images we calculate the number of columns and rows". Each view is an image file or a rosbag2
directory (a bag snippet), whose images on `--topic` are all measured and the median taken.
From a bag, `--camera-info-out` also saves the camera's CameraInfo as camera_info YAML.

    calibrate --near near.png --far far.png --out config/paper_calibration.yaml
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import cv2
import numpy as np

from dock_perception.camera_info_yaml import read_camera_info_yaml, write_camera_info_yaml
from dock_perception.camera_model import CameraModel
from dock_perception.errors import DockPerceptionError, FrameError
from dock_perception.estimators import PaperCalibration, write_paper_calibration
from dock_perception.frames import decode_image
from dock_perception.square_detector import SquareDetector

__all__ = ['load_view', 'main', 'measure', 'read_bag_images']


def load_view(path: pathlib.Path, topic: str) -> tuple[list[np.ndarray], CameraModel | None]:
    """Return the bgr8 frames of an image file or of a bag's topic, and the bag's camera."""
    if path.is_file():
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise FrameError(f'{path} is not an image OpenCV reads')
        return [image], None
    if not path.is_dir():
        raise FrameError(f'{path}: no such image file or bag directory')
    frames, camera = read_bag_images(path, topic)
    if not frames:
        raise FrameError(f'bag {path} has no images on {topic}')
    return frames, camera


def read_bag_images(path: pathlib.Path, topic: str
                    ) -> tuple[list[np.ndarray], CameraModel | None]:
    """Return the bgr8 frames on a rosbag2 bag's image topic, and its first calibrated camera.

    The camera comes from the `camera_info` topic beside the image topic, if there is one.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError  # only bags need rosbags
    from rosbags.typesys import Stores, get_typestore

    frames, camera = [], None
    info_topic = topic.rsplit('/', 1)[0] + '/camera_info'
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        reader.open()
    except (AnyReaderError, OSError) as exc:
        raise FrameError(f'{path} is not a readable rosbag2 bag: {exc}') from exc
    try:
        connections = [c for c in reader.connections if c.topic in (topic, info_topic)]
        for connection, _, raw in reader.messages(connections=connections):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == topic:
                frames.append(decode_image(msg.height, msg.width, msg.encoding, msg.step,
                                           msg.data))
            elif camera is None and np.any(msg.k):
                camera = CameraModel(msg.width, msg.height, np.reshape(msg.k, (3, 3)),
                                     np.asarray(msg.d), msg.distortion_model)
    finally:
        reader.close()
    return frames, camera


def measure(frames: list[np.ndarray], camera: CameraModel | None = None) -> tuple[float, float]:
    """Return the median (rows, columns) of the square over frames where all of it is seen."""
    detector = SquareDetector(camera=camera)
    sizes = []
    for frame in frames:
        detection = detector.detect(frame)
        if detection is not None and not detection.partial:
            sizes.append(detection.bbox[3:1:-1])
    if not sizes:
        raise FrameError(f'the whole square was found in none of {len(frames)} frame(s)')
    rows, columns = np.median(np.array(sizes, dtype=np.float64), axis=0)
    return float(rows), float(columns)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='calibrate', description=__doc__.split('\n\n')[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--near', type=pathlib.Path, required=True,
                        help='image or bag directory with the square at the near distance')
    parser.add_argument('--far', type=pathlib.Path, required=True,
                        help='image or bag directory with the square at the far distance')
    parser.add_argument('--near-distance', type=float, default=1.0,
                        help='robot centre to square in the near view, m (default 1)')
    parser.add_argument('--far-distance', type=float, default=2.0,
                        help='robot centre to square in the far view, m (default 2)')
    parser.add_argument('--topic', default='camera/image_raw',
                        help='image topic in bags (default camera/image_raw)')
    parser.add_argument('--camera-info', type=pathlib.Path,
                        help='camera_info YAML of the camera, for undistorted shape checks')
    parser.add_argument('--camera-info-out', type=pathlib.Path,
                        help="write the bag's CameraInfo here as camera_info YAML")
    parser.add_argument('--out', type=pathlib.Path, required=True,
                        help='calibration YAML to write')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        camera = read_camera_info_yaml(args.camera_info)[1] if args.camera_info else None
        topic = args.topic if args.topic.startswith('/') else '/' + args.topic
        near_frames, near_camera = load_view(args.near, topic)
        far_frames, far_camera = load_view(args.far, topic)
        camera = camera or near_camera or far_camera
        near, far = measure(near_frames, camera), measure(far_frames, camera)
        calibration = PaperCalibration(near[0], near[1], far[0], far[1], args.near_distance,
                                       args.far_distance)
        write_paper_calibration(args.out, calibration)
        if args.camera_info_out:
            if camera is None:
                raise FrameError('--camera-info-out: no calibrated CameraInfo in the bags')
            write_camera_info_yaml(args.camera_info_out, camera)
    except DockPerceptionError as exc:
        print(f'calibrate: {exc}', file=sys.stderr)
        return 2
    print(f'calibrate: {args.out}: rows {near[0]:.1f} -> {far[0]:.1f}, columns '
          f'{near[1]:.1f} -> {far[1]:.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
