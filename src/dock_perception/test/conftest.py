"""Make the frame generator of these tests importable as `perception_synthetic`."""

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
