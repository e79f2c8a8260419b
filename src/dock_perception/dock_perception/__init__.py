"""Orange-square perception: alpha (bearing) and distance of the docking station from a camera."""
