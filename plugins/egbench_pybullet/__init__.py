"""PyBullet simulator plugin for egbench."""
