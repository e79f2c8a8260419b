"""The scene from above encodes its entities; the layout file is the one the code builds."""

from __future__ import annotations

import json
import math
import pathlib

from dock_viz.layout import layout_json
from dock_viz.scene import scene_update
from dock_viz.topdown import Pose2D

LAYOUT_FILE = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'dock.foxglove-layout.json'


def test_scene_has_square_paths_and_robot() -> None:
    """With a path, the update carries the square, the limits, the paths and the robot."""
    path = [Pose2D(2.0, 0.0, math.pi), Pose2D(1.9, 0.05, math.pi)]
    encoded = scene_update(5_000_000_000, path, path, math.radians(80), label='trial 3').encode()
    for entity in (b'square', b'limits', b'paths', b'robot', b'trial 3'):
        assert entity in encoded


def test_scene_without_a_path_has_no_robot() -> None:
    """Before any observation of a trial there is nowhere to draw the robot."""
    encoded = scene_update(0, [], [], math.radians(80)).encode()
    assert b'square' in encoded and b'robot' not in encoded


def test_layout_file_is_generated_from_the_code() -> None:
    """The installed layout is `python -m dock_viz.layout`'s output: regenerate it on change."""
    assert LAYOUT_FILE.read_text() == layout_json()


def test_layout_uses_only_channels_the_node_serves() -> None:
    """Every topic in the layout is a channel of foxglove_node (names kept in one place)."""
    text = LAYOUT_FILE.read_text()
    from dock_viz.foxglove_node import CHANNELS  # noqa: PLC0415 (imports rclpy)
    used = {t for t in _strings(json.loads(text)) if t.startswith('/')}
    topics = {u.split('.')[0] for u in used}
    assert topics and topics <= set(CHANNELS), topics - set(CHANNELS)
    assert {'/dock/scene', '/camera/image', '/dock/debug_image'} <= topics


def _strings(value):
    if isinstance(value, dict):
        for key, item in value.items():
            yield key
            yield from _strings(item)
    elif isinstance(value, list):
        for item in value:
            yield from _strings(item)
    elif isinstance(value, str):
        yield value
