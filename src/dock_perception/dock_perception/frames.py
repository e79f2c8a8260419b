"""Raw image buffers (as sensor_msgs/Image carries them) to bgr8 arrays, without ROS."""

from __future__ import annotations

import cv2
import numpy as np

from dock_perception.errors import FrameError

__all__ = ['CHANNELS', 'decode_image']

CHANNELS = {'bgr8': 3, 'rgb8': 3, 'mono8': 1}
"""The encodings accepted, and their channels of one byte each."""


def decode_image(height: int, width: int, encoding: str, step: int, data: bytes | np.ndarray
                 ) -> np.ndarray:
    """Return a bgr8 HxWx3 array for an image buffer; raise FrameError when it is not one."""
    if encoding not in CHANNELS:
        raise FrameError(f'unsupported encoding {encoding!r}; accepted: '
                         f'{", ".join(CHANNELS)}', 'encoding')
    if height <= 0 or width <= 0:
        raise FrameError(f'empty image: {width}x{height}', 'empty')
    channels = CHANNELS[encoding]
    row = width * channels
    if isinstance(data, np.ndarray):
        buffer = data.astype(np.uint8, copy=False).ravel()
    else:
        buffer = np.frombuffer(data, dtype=np.uint8)
    if step < row:
        raise FrameError(f'step {step} is shorter than a row of {width} {encoding} pixels '
                         f'({row} bytes)', 'step')
    if buffer.size != step * height:
        raise FrameError(f'data holds {buffer.size} bytes, but {height} rows of step {step} '
                         f'need {step * height}', 'size')
    pixels = buffer.reshape(height, step)[:, :row].reshape(height, width, channels)
    if encoding == 'bgr8':
        return np.ascontiguousarray(pixels)
    if encoding == 'rgb8':
        return cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR)
    return cv2.cvtColor(pixels, cv2.COLOR_GRAY2BGR)
