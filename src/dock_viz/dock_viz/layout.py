"""The Foxglove layout for foxglove_node's channels, in the format the Foxglove app exports.

`python -m dock_viz.layout > src/dock_viz/config/dock.foxglove-layout.json` writes the file the
package installs to share/dock_viz/config/ (a test holds the two equal). In the Foxglove app:
Layouts, Import from file. It shows the scene from above, the camera image and perception's
debug image, alpha and distance over time (perceived and, in the simulator, true), the
commanded turn rate, and the trial events.

The format is the app's layout export: `configById` (each panel's settings, keyed by
`<panel type>!<id>`) and `layout`, a tree of two-way splits (react-mosaic's), which Foxglove
Studio 1.x and its fork Lichtblick read too; tests/test_foxglove_app.py opens it in Foxglove
Studio 1.48 and checks every panel draws.
"""

from __future__ import annotations

import json
from typing import Any

from dock_viz.scene import FRAME_ID

__all__ = ['layout', 'layout_json']

CALIBRATION_TOPIC = '/camera/calibration'


class _Builder:
    """Collects panel configs under unique ids while the split tree is built."""

    def __init__(self) -> None:
        self.config_by_id: dict[str, dict[str, Any]] = {}

    def panel(self, panel_type: str, title: str, config: dict[str, Any]) -> str:
        panel_id = f'{panel_type}!{len(self.config_by_id) + 1}'
        self.config_by_id[panel_id] = {**config, 'foxglovePanelTitle': title}
        return panel_id

    def image(self, topic: str, title: str) -> str:
        # Both images are the camera's geometry, so both take its calibration. The Foxglove app
        # reads image and calibration from imageMode; Foxglove Studio 1.x's Image panel
        # subscribes the topics marked visible and names the calibration per topic.
        return self.panel('Image', title, {
            'imageMode': {'imageTopic': topic, 'calibrationTopic': CALIBRATION_TOPIC},
            'topics': {topic: {'visible': True, 'cameraInfoTopic': CALIBRATION_TOPIC}}})

    def plot(self, title: str, series: list[tuple[str, str]]) -> str:
        return self.panel('Plot', title, {'paths': [
            {'value': value, 'label': label, 'enabled': True, 'timestampMethod': 'receiveTime'}
            for value, label in series], 'showLegend': True})


def _split(direction: str, items: list[str | dict[str, Any]]) -> str | dict[str, Any]:
    """Equal parts in a row or a column, as nested two-way splits."""
    if len(items) == 1:
        return items[0]
    return {'direction': direction, 'first': items[0], 'second': _split(direction, items[1:]),
            'splitPercentage': 100.0 / len(items)}


def layout() -> dict[str, Any]:
    """Scene and images on top (60% of the height); alpha, distance, turn rate and trials below."""
    b = _Builder()
    scene = b.panel('3D', 'from above (square frame)', {
        'followTf': FRAME_ID, 'cameraState': {'perspective': False, 'distance': 7.0},
        'topics': {'/dock/scene': {'visible': True}}})
    top = _split('row', [scene, b.image('/camera/image', 'camera'),
                         b.image('/dock/debug_image', 'perception')])
    bottom = _split('row', [
        b.plot('alpha (deg)', [('/dock/observation.alpha_deg', 'perceived'),
                               ('/sim/ground_truth.alpha_deg', 'true')]),
        b.plot('distance (m)', [('/dock/observation.distance_m', 'perceived'),
                                ('/sim/ground_truth.distance_m', 'true')]),
        b.plot('turn rate (deg/s)', [('/cmd_vel.turn_deg_s', 'commanded')]),
        b.panel('RawMessages', 'trial events', {'topicPath': '/dock/trial'}),
    ])
    return {'configById': b.config_by_id, 'globalVariables': {}, 'userNodes': {},
            'playbackConfig': {'speed': 1.0},
            'layout': {'direction': 'column', 'first': top, 'second': bottom,
                       'splitPercentage': 60.0}}


def layout_json() -> str:
    """The layout as the file holds it: indented JSON, one trailing newline."""
    return json.dumps(layout(), indent=2) + '\n'


if __name__ == '__main__':
    print(layout_json(), end='')
