"""Errors raised by dock_perception."""

from __future__ import annotations

__all__ = ['CalibrationError', 'CameraModelError', 'DockPerceptionError', 'FrameError',
           'SourceError']


class DockPerceptionError(Exception):
    """Base class of every error dock_perception raises on purpose."""


class CameraModelError(DockPerceptionError, ValueError):
    """A camera model (CameraInfo or its YAML file) that cannot describe a camera."""


class FrameError(DockPerceptionError, ValueError):
    """An image that cannot be read: empty, wrong shape, unsupported encoding, bad step."""

    def __init__(self, message: str, kind: str = 'frame') -> None:
        super().__init__(message)
        self.kind = kind
        """What is wrong, in a word (`encoding`, `empty`, `step`, `size`, `frame`)."""


class CalibrationError(DockPerceptionError, ValueError):
    """A paper-estimator calibration that is missing, malformed or degenerate."""


class SourceError(DockPerceptionError, OSError):
    """A video source (device, file, stream) that cannot be opened or read."""
