"""calibrate_camera: a camera's intrinsics from chessboard views, as camera_info YAML.

The views are image files (a folder, or a glob pattern) or the images of a rosbag2 bag on
`--topic`. In each, OpenCV finds the chessboard's inner corners (`--board COLSxROWS`, the
squares `--square-m` wide) and refines them to a fraction of a pixel; OpenCV's calibration then
fits either the pinhole model with plumb_bob distortion (`cv2.calibrateCamera`, five
coefficients) or the equidistant fisheye (`cv2.fisheye.calibrate`, four). The result is a
camera_info YAML file in camera_calibration_parsers' layout, which camera_node reads from
`camera_info_url`.

    calibrate_camera --images 'shots/*.png' --board 9x6 --square-m 0.025 --out camera.yaml
    calibrate_camera --bag bags/chessboard --model fisheye --out fisheye.yaml
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import pathlib
import sys

import cv2
import numpy as np

from dock_perception.calibrate import read_bag_images
from dock_perception.camera_info_yaml import write_camera_info_yaml
from dock_perception.camera_model import CameraModel
from dock_perception.errors import CalibrationError, DockPerceptionError, FrameError

__all__ = ['Calibration', 'calibrate', 'find_corners', 'main', 'read_images']

MODELS = {'pinhole': 'plumb_bob', 'fisheye': 'equidistant'}
"""The camera models calibrate_camera fits, and the distortion_model CameraInfo names them."""

IMAGE_SUFFIXES = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.ppm', '.pgm')
MIN_VIEWS = 5
"""Fewer views than this do not constrain the intrinsics and the distortion together."""

_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-4)


@dataclasses.dataclass(frozen=True)
class Calibration:
    """A fitted camera and how well it explains its views."""

    camera: CameraModel
    """The fitted intrinsics and distortion."""
    rms_px: float
    """Root-mean-square reprojection error over every corner of every view, pixels."""
    views: int
    """How many views the fit used."""


def read_images(spec: str) -> list[tuple[str, np.ndarray]]:
    """Return (name, bgr8 image) of a folder's image files or of the files a glob matches."""
    path = pathlib.Path(spec)
    if path.is_dir():
        names = sorted(str(p) for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    else:
        names = sorted(glob.glob(spec))
    if not names:
        raise FrameError(f'no image files at {spec!r} (a folder of {", ".join(IMAGE_SUFFIXES)} '
                         'files, or a glob such as "shots/*.png")')
    images = []
    for name in names:
        image = cv2.imread(name, cv2.IMREAD_COLOR)
        if image is None:
            raise FrameError(f'{name} is not an image OpenCV reads')
        images.append((name, image))
    return images


def board_points(board: tuple[int, int], square_m: float) -> np.ndarray:
    """The inner corners (cols x rows) of the chessboard in its own plane, metres (N, 3)."""
    cols, rows = board
    grid = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square_m
    return np.column_stack([grid, np.zeros(len(grid))]).astype(np.float32)


def find_corners(image: np.ndarray, board: tuple[int, int]) -> np.ndarray | None:
    """The chessboard's inner corners in an image (N, 1, 2), refined; None where not found.

    OpenCV's classic detector first, its sub-pixel refinement after; where it finds nothing,
    the sector-based detector (`findChessboardCornersSB`, sub-pixel itself), which also
    finds a strongly tilted board through a fisheye (OpenCV 4.6's classic detector missed
    two of test_calibrate_camera's ten fisheye views).
    """
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCorners(grey, board, flags=flags)
    if found:
        return cv2.cornerSubPix(grey, corners, (5, 5), (-1, -1), _SUBPIX_CRITERIA)
    found, corners = cv2.findChessboardCornersSB(grey, board)
    return corners.reshape(-1, 1, 2).astype(np.float32) if found else None


def calibrate(views: list[np.ndarray], size: tuple[int, int], board: tuple[int, int],
              square_m: float, model: str = 'pinhole') -> Calibration:
    """Fit a camera to the corners found in views (each (N, 1, 2)) of images width x height."""
    if model not in MODELS:
        raise CalibrationError(f'unknown camera model {model!r}; one of {", ".join(MODELS)}')
    if len(views) < MIN_VIEWS:
        raise CalibrationError(f'the chessboard was found in {len(views)} view(s); '
                               f'calibration needs at least {MIN_VIEWS}, from several angles')
    objects = board_points(board, square_m)
    width, height = size
    try:
        if model == 'pinhole':
            rms, k, d, _, _ = cv2.calibrateCamera([objects] * len(views), views, size, None,
                                                  None)
        else:
            flags = (cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_CHECK_COND
                     | cv2.fisheye.CALIB_FIX_SKEW)
            rms, k, d, _, _ = cv2.fisheye.calibrate(
                [objects.reshape(-1, 1, 3).astype(np.float64)] * len(views),
                [v.reshape(-1, 1, 2).astype(np.float64) for v in views], size, None, None,
                flags=flags,
                criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-10))
    except cv2.error as exc:
        raise CalibrationError(f'OpenCV could not calibrate from these views (take views at '
                               f'more varied angles): {exc.err}') from exc
    camera = CameraModel(width, height, k, np.ravel(d), MODELS[model])
    return Calibration(camera, float(rms), len(views))


def _parse_board(text: str) -> tuple[int, int]:
    try:
        cols, rows = (int(v) for v in text.lower().split('x'))
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: give the inner corners as COLSxROWS, '
                                         'e.g. 9x6') from None
    if cols < 2 or rows < 2:
        raise argparse.ArgumentTypeError(f'{text!r}: at least 2x2 inner corners')
    return cols, rows


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not value > 0 or value == float('inf'):
        raise argparse.ArgumentTypeError(f'{text!r}: a positive number of metres')
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='calibrate_camera', description=__doc__.split('\n\n')[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog='\n\n'.join(__doc__.split('\n\n')[2:]))
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--images', help='a folder of chessboard images, or a glob pattern')
    source.add_argument('--bag', type=pathlib.Path, help='a rosbag2 bag (folder) of images')
    parser.add_argument('--topic', default='camera/image_raw',
                        help='image topic in the bag (default camera/image_raw)')
    parser.add_argument('--board', type=_parse_board, default=(9, 6),
                        help="the chessboard's inner corners, COLSxROWS (default 9x6)")
    parser.add_argument('--square-m', type=_positive, default=0.025,
                        help='side of one chessboard square, metres (default 0.025)')
    parser.add_argument('--model', choices=tuple(MODELS), default='pinhole',
                        help='pinhole (plumb_bob distortion, default) or fisheye (equidistant)')
    parser.add_argument('--max-views', type=int, default=40,
                        help='use at most this many views, evenly spread (default 40)')
    parser.add_argument('--camera-name', default='camera', help='camera_name in the YAML')
    parser.add_argument('--out', type=pathlib.Path, required=True,
                        help='camera_info YAML to write')
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.images is not None:
            images = read_images(args.images)
        else:
            topic = args.topic if args.topic.startswith('/') else '/' + args.topic
            frames, _ = read_bag_images(args.bag, topic)
            if not frames:
                raise FrameError(f'bag {args.bag} has no images on {topic}')
            images = [(f'{args.bag}#{i}', frame) for i, frame in enumerate(frames)]
        sizes = {(image.shape[1], image.shape[0]) for _, image in images}
        if len(sizes) != 1:
            raise FrameError(f'the views differ in size ({sorted(sizes)}): one camera, one size')
        views = []
        for name, image in images:
            corners = find_corners(image, args.board)
            if corners is None:
                print(f'calibrate_camera: no {args.board[0]}x{args.board[1]} chessboard in '
                      f'{name}', file=sys.stderr)
            else:
                views.append(corners)
        if len(views) > args.max_views:
            keep = np.linspace(0, len(views) - 1, args.max_views).round().astype(int)
            views = [views[i] for i in keep]
        result = calibrate(views, sizes.pop(), args.board, args.square_m, args.model)
        write_camera_info_yaml(args.out, result.camera, args.camera_name)
    except DockPerceptionError as exc:
        print(f'calibrate_camera: {exc}', file=sys.stderr)
        return 2
    k = result.camera.k
    print(f'calibrate_camera: {args.out}: {result.camera.distortion_model} from {result.views} '
          f'of {len(images)} views, fx {k[0, 0]:.2f} fy {k[1, 1]:.2f} cx {k[0, 2]:.2f} '
          f'cy {k[1, 2]:.2f}, D {np.round(result.camera.d, 5).tolist()}, reprojection RMS '
          f'{result.rms_px:.3f} px')
    return 0


if __name__ == '__main__':
    sys.exit(main())
