"""MuJoCo simulator plugin for egbench."""
