"""egbench: a plugin-based, multi-backend benchmark harness for multi-fingered grasp synthesis.

Importing this package imports no simulator, no torch and no rerun: those live in plugins and in the
functions that need them.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("egbench")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
