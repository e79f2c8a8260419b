"""OpenCV VideoCapture behind a small interface: a device, a video file or a stream URL.

`VideoSource.read()` returns a frame, None at the end of a file that does not loop, or raises
SourceError when the source cannot be opened or stops delivering (a device unplugged, a stream
dropped); the caller closes it and opens it again later.
"""

from __future__ import annotations

import pathlib
from typing import Any, Callable

import cv2
import numpy as np

from dock_perception.errors import SourceError

__all__ = ['VideoSource', 'kind_of']


def kind_of(source: str) -> str:
    """Return 'device' (an index or /dev/video*), 'stream' (a URL) or 'file'."""
    if source.isdigit() or source.startswith('/dev/'):
        return 'device'
    if '://' in source and not source.startswith('file://'):
        return 'stream'
    return 'file'


class VideoSource:
    """One video source, opened on demand; frames resized to (width, height) when given."""

    def __init__(self, source: str, width: int = 0, height: int = 0, loop: bool = False,
                 capture_factory: Callable[..., Any] = cv2.VideoCapture) -> None:
        if not source:
            raise SourceError('no video source given')
        self.source = source
        self.kind = kind_of(source)
        self.width, self.height = width, height
        self.loop = loop
        self._factory = capture_factory
        self._capture: Any = None

    @property
    def is_open(self) -> bool:
        """True while a capture is open."""
        return self._capture is not None

    def open(self) -> None:
        """Open the source; raise SourceError saying why it cannot be."""
        target: Any = self.source
        if self.kind == 'device' and self.source.isdigit():
            target = int(self.source)
        if self.kind == 'file':
            target = self.source.removeprefix('file://')
            if not pathlib.Path(target).is_file():
                raise SourceError(f'cannot open video file {target}: no such file')
        capture = self._factory(target)
        if not capture.isOpened():
            capture.release()
            raise SourceError(f'cannot open {self.kind} {self.source!r} with OpenCV '
                              '(missing, busy, or not a format OpenCV reads)')
        if self.kind == 'device' and self.width > 0 and self.height > 0:
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        self._capture = capture

    def read(self) -> np.ndarray | None:
        """Return the next bgr8 frame, or None at the end of a file that does not loop."""
        if self._capture is None:
            self.open()
        ok, frame = self._capture.read()
        if not ok and self.kind == 'file' and self.loop:
            self._capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self._capture.read()
        if not ok or frame is None:
            if self.kind == 'file':
                return None
            self.close()
            raise SourceError(f'{self.kind} {self.source!r} stopped delivering frames')
        if frame.ndim == 2:
            frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
        if self.width > 0 and self.height > 0 and frame.shape[:2] != (self.height, self.width):
            frame = cv2.resize(frame, (self.width, self.height), interpolation=cv2.INTER_AREA)
        return frame

    def close(self) -> None:
        """Release the capture, if open."""
        if self._capture is not None:
            self._capture.release()
            self._capture = None
