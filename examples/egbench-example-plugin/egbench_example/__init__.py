"""Example egbench plugins: the ``antipodal_example`` contact generator, the ``cubes_example`` object set and the
``tri_jaw`` gripper.

A gripper plugin is a folder, not code: the ``egbench.grippers`` entry point ``tri_jaw = "egbench_example:tri_jaw"``
names the attribute below, an ``importlib.resources`` Traversable of the folder shipped as package data.
"""

from importlib.resources import files

tri_jaw = files(__name__) / "grippers" / "tri_jaw"
