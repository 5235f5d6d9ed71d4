"""Built-in gripper folders, shipped as package data and registered under ``egbench.grippers``."""

from importlib.resources import files

barrett_bh8_280 = files(__name__) / "barrett_bh8_280"
parallel_jaw = files(__name__) / "parallel_jaw"
ruth = files(__name__) / "ruth"
kinova_kg3 = files(__name__) / "kinova_kg3"
robotiq_3f = files(__name__) / "robotiq_3f"
four_finger = files(__name__) / "four_finger"
