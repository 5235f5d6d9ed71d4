"""SAPIEN simulator plugin for egbench."""
