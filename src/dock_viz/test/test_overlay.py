"""The demo's overlay keeps the frame's size and draws text and the inset where it says."""

from __future__ import annotations

import math

import numpy as np

from dock_viz.overlay import annotate, FrameInfo
from dock_viz.topdown import Pose2D


def test_overlay_draws_text_band_and_inset() -> None:
    """The top band and the bottom-right inset change; the rest of the frame does not."""
    frame = np.full((480, 640, 3), 128, np.uint8)
    path = [Pose2D(2.0 - 0.1 * i, 0.02 * i, math.pi) for i in range(15)]
    out = annotate(frame, FrameInfo(4, 15, 0.05, 0.6, 'left', 'docked'), path)
    assert out.shape == frame.shape and out is not frame
    assert (out[:56] != 128).any()
    inset = out[480 - 208:480 - 8, 640 - 208:640 - 8]
    assert (inset != 128).all(axis=2).mean() > 0.9
    assert np.array_equal(out[300:400, :200], frame[300:400, :200])
    green = (inset[..., 1] > 150) & (inset[..., 0] < 100)
    assert green.sum() > 50, 'the path is drawn in green'


def test_overlay_without_a_path_still_labels() -> None:
    """An empty path gives the inset panel without a path."""
    frame = np.zeros((480, 640, 3), np.uint8)
    out = annotate(frame, FrameInfo(1, 0, 0.0, 2.0, 'right'), [])
    assert (out[:56] > 0).any()
