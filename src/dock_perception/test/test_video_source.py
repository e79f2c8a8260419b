"""Video sources: files that loop or end, missing sources, a device that vanishes."""

from __future__ import annotations

import pathlib

import cv2
import numpy as np
import pytest

from dock_perception.errors import SourceError
from dock_perception.video_source import VideoSource, kind_of


def _video(path: pathlib.Path, count: int) -> pathlib.Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*'FFV1'), 10, (64, 48))
    for i in range(count):
        writer.write(np.full((48, 64, 3), 10 * i, np.uint8))
    writer.release()
    return path


def test_kinds_of_source() -> None:
    """Indices and /dev paths are devices, URLs streams, the rest files."""
    assert [kind_of(s) for s in ('0', '/dev/video0', 'rtsp://cam/1', 'http://x/y.mjpg',
                                 'file:///a.avi', 'clip.mp4')] == [
        'device', 'device', 'stream', 'stream', 'file', 'file']


def test_a_file_that_loops_starts_again(tmp_path: pathlib.Path) -> None:
    """With loop, frame 4 of a 3-frame file is frame 1 again, resized as asked."""
    source = VideoSource(str(_video(tmp_path / 'a.avi', 3)), 32, 24, loop=True)
    frames = [source.read() for _ in range(4)]
    assert all(f.shape == (24, 32, 3) for f in frames)
    assert frames[3].mean() == pytest.approx(frames[0].mean(), abs=1)
    assert frames[1].mean() == pytest.approx(10, abs=1)


def test_a_file_that_does_not_loop_ends(tmp_path: pathlib.Path) -> None:
    """Without loop, read() returns None after the last frame."""
    source = VideoSource(str(_video(tmp_path / 'b.avi', 2)))
    assert source.read() is not None and source.read() is not None
    assert source.read() is None


def test_missing_sources_say_so(tmp_path: pathlib.Path) -> None:
    """A missing file and an unopenable device raise SourceError naming them."""
    with pytest.raises(SourceError, match='no such file'):
        VideoSource(str(tmp_path / 'none.avi')).open()
    with pytest.raises(SourceError, match="cannot open device '/dev/video99'"):
        VideoSource('/dev/video99').open()
    with pytest.raises(SourceError, match='no video source'):
        VideoSource('')


class FlakyCapture:
    """A capture that delivers `frames` frames, then fails as an unplugged camera does."""

    opened = 0

    def __init__(self, target: object, frames: int = 2) -> None:
        FlakyCapture.opened += 1
        self.left = frames

    def isOpened(self) -> bool:  # noqa: N802 - OpenCV's name
        return True

    def set(self, prop: int, value: float) -> bool:
        return True

    def read(self) -> tuple[bool, np.ndarray | None]:
        self.left -= 1
        return (True, np.zeros((48, 64, 3), np.uint8)) if self.left >= 0 else (False, None)

    def release(self) -> None:
        self.left = 0


def test_a_vanishing_device_raises_and_reopens() -> None:
    """A device that stops delivering raises SourceError, is closed, and opens again."""
    FlakyCapture.opened = 0
    source = VideoSource('/dev/video0', capture_factory=FlakyCapture)
    assert source.read() is not None and source.read() is not None
    with pytest.raises(SourceError, match='stopped delivering'):
        source.read()
    assert not source.is_open
    assert source.read() is not None and FlakyCapture.opened == 2
