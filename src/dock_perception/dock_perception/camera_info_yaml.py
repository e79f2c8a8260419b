"""Read and write camera calibration files in the ROS camera_info YAML format.

The format is camera_calibration_parsers': `image_width`, `image_height`, `camera_name`,
`camera_matrix`, `distortion_model`, `distortion_coefficients`, `rectification_matrix` and
`projection_matrix`, each matrix as `rows`, `cols`, `data`. A monocular camera's rectification
is the identity and its projection [K | 0]; those two are written so, and not needed on reading.
"""

from __future__ import annotations

import pathlib
from typing import Any
from urllib.parse import unquote, urlparse

import numpy as np
import yaml

from dock_perception.camera_model import CameraModel
from dock_perception.errors import CameraModelError

__all__ = ['dump_camera_info_yaml', 'load_camera_info_yaml', 'path_of_url',
           'read_camera_info_yaml', 'write_camera_info_yaml']


def path_of_url(url: str) -> pathlib.Path:
    """Return the file a camera_info_url names, as camera_info_manager reads them.

    `file:///abs/path.yaml`, a plain path, or `package://pkg/path.yaml` (the file `path.yaml`
    in the installed share folder of the ROS package `pkg`).
    """
    parsed = urlparse(url)
    if parsed.scheme in ('', 'file'):
        return pathlib.Path(unquote(parsed.path if parsed.scheme else url))
    if parsed.scheme == 'package':
        # Only package:// needs the ament index, so the other forms work without ROS.
        from ament_index_python.packages import (get_package_share_directory,
                                                 PackageNotFoundError)
        try:
            share = get_package_share_directory(parsed.netloc)
        except (PackageNotFoundError, ValueError, OSError) as exc:
            raise CameraModelError(f'camera_info_url {url!r}: no installed ROS package '
                                   f'{parsed.netloc!r} ({exc})') from None
        return pathlib.Path(share) / unquote(parsed.path).lstrip('/')
    raise CameraModelError(f'unsupported camera_info_url scheme {parsed.scheme!r} in {url!r}; '
                           'use file:///path/to/camera.yaml or package://pkg/path/camera.yaml')


def _matrix(doc: dict[str, Any], key: str, rows: int, cols: int | None = None) -> np.ndarray:
    try:
        entry = doc[key]
        data = np.asarray(entry['data'], dtype=np.float64)
        shape = (int(entry['rows']), int(entry['cols']))
    except (KeyError, TypeError, ValueError) as exc:
        raise CameraModelError(f'camera_info YAML: {key} is missing or malformed ({exc})') from exc
    wanted = (rows, shape[1] if cols is None else cols)
    if shape != wanted or data.size != rows * shape[1]:
        raise CameraModelError(f'camera_info YAML: {key} is {shape} with {data.size} values')
    return data.reshape(shape)


def load_camera_info_yaml(text: str) -> tuple[str, CameraModel]:
    """Parse camera_info YAML text; return (camera_name, model)."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CameraModelError(f'camera_info YAML does not parse: {exc}') from exc
    if not isinstance(doc, dict):
        raise CameraModelError('camera_info YAML must be a mapping')
    try:
        width, height = int(doc['image_width']), int(doc['image_height'])
    except (KeyError, TypeError, ValueError) as exc:
        raise CameraModelError(f'camera_info YAML: image_width/image_height ({exc})') from exc
    k = _matrix(doc, 'camera_matrix', 3, 3)
    d = _matrix(doc, 'distortion_coefficients', 1).ravel()
    model = CameraModel(width, height, k, d, str(doc.get('distortion_model', 'plumb_bob')))
    return str(doc.get('camera_name', 'camera')), model


def dump_camera_info_yaml(model: CameraModel, camera_name: str = 'camera') -> str:
    """Return camera_info YAML text for a model."""
    def matrix(values: np.ndarray) -> dict[str, Any]:
        values = np.atleast_2d(values)
        return {'rows': values.shape[0], 'cols': values.shape[1],
                'data': [float(v) for v in values.ravel()]}

    doc = {
        'image_width': model.width,
        'image_height': model.height,
        'camera_name': camera_name,
        'camera_matrix': matrix(model.k),
        'distortion_model': model.distortion_model,
        'distortion_coefficients': matrix(model.d),
        'rectification_matrix': matrix(np.eye(3)),
        'projection_matrix': matrix(np.hstack([model.k, np.zeros((3, 1))])),
    }
    return yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def read_camera_info_yaml(path: pathlib.Path | str) -> tuple[str, CameraModel]:
    """Read a camera_info YAML file; return (camera_name, model)."""
    try:
        text = pathlib.Path(path).read_text()
    except OSError as exc:
        raise CameraModelError(f'cannot read camera_info file {path}: {exc}') from exc
    return load_camera_info_yaml(text)


def write_camera_info_yaml(path: pathlib.Path | str, model: CameraModel,
                           camera_name: str = 'camera') -> None:
    """Write a camera_info YAML file."""
    pathlib.Path(path).write_text(dump_camera_info_yaml(model, camera_name))
