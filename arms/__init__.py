"""Built-in arm folders (data), registered under ``egbench.arms``."""

from importlib.resources import files

ur5 = files(__name__) / "ur5"
