"""The Foxglove layout for foxglove_node's channels, built with foxglove-sdk's layout types.

`python -m dock_viz.layout > src/dock_viz/config/dock.foxglove-layout.json` writes the file the
package installs to share/dock_viz/config/ (a test holds the two equal). In the Foxglove app:
Layouts, Import from file. It shows the scene from above, the camera image and perception's
debug image, alpha and distance over time (perceived and, in the simulator, true), the
commanded turn rate, and the trial events.
"""

from __future__ import annotations

import json

import foxglove.layouts as fl

from dock_viz.scene import FRAME_ID

__all__ = ['layout', 'layout_json']


def _image(topic: str, title: str) -> fl.ImagePanel:
    return fl.ImagePanel(title=title, config=fl.ImageConfig(
        image_mode=fl.ImageModeConfig(image_topic=topic)))


def _plot(title: str, series: list[tuple[str, str]]) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=value, label=label) for value, label in series],
        show_legend=True))


def layout() -> fl.Layout:
    """Scene and images on top; alpha, distance, turn rate and trials below."""
    scene = fl.ThreeDeePanel(title='from above (square frame)', config=fl.ThreeDeeConfig(
        follow_tf=FRAME_ID, fixed_frame=FRAME_ID,
        camera_state=fl.ThreeDeeCameraState(perspective=False, distance=7.0),
        topics={'/dock/scene': fl.BaseRendererSceneUpdateTopicSettings(visible=True)}))
    top = fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=1, content=scene),
        fl.SplitItem(proportion=1, content=_image('/camera/image', 'camera')),
        fl.SplitItem(proportion=1, content=_image('/dock/debug_image', 'perception')),
    ])
    bottom = fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=1, content=_plot('alpha (deg)', [
            ('/dock/observation.alpha_deg', 'perceived'),
            ('/sim/ground_truth.alpha_deg', 'true')])),
        fl.SplitItem(proportion=1, content=_plot('distance (m)', [
            ('/dock/observation.distance_m', 'perceived'),
            ('/sim/ground_truth.distance_m', 'true')])),
        fl.SplitItem(proportion=1, content=_plot('turn rate (deg/s)', [
            ('/cmd_vel.turn_deg_s', 'commanded')])),
        fl.SplitItem(proportion=1, content=fl.RawMessagesPanel(
            title='trial events', config=fl.RawMessagesConfig(topic_path='/dock/trial'))),
    ])
    return fl.Layout(content=fl.SplitContainer(direction='column', items=[
        fl.SplitItem(proportion=3, content=top), fl.SplitItem(proportion=2, content=bottom)]))


def layout_json() -> str:
    """The layout as the file holds it: indented JSON, one trailing newline."""
    return json.dumps(json.loads(layout().to_json()), indent=2) + '\n'


if __name__ == '__main__':
    print(layout_json(), end='')
