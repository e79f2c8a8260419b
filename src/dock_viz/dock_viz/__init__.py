"""Watching the graph: the robot's path from above, Foxglove's scene, the demo's overlay.

- `dock_viz.topdown`: the robot's path in the square's frame, from observations and turns.
- `dock_viz.scene`: that view as a Foxglove SceneUpdate.
- `dock_viz.overlay`: the demo video's frames: the state, action and outcome written on the
  camera image, and the path from above in an inset.
- `dock_viz.foxglove_node`: the graph's topics served to the Foxglove app.
"""
