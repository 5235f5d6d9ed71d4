"""A contact generator that counts its ``propose`` calls (the list-protocol tests: one plan per trial)."""

from __future__ import annotations

from egbench_random.generator import RandomContactGenerator


class CountingGenerator(RandomContactGenerator):
    """The ``random`` generator, counting the calls of this process in ``CALLS``."""

    CALLS = 0

    def propose(self, cloud, gripper, rng):
        CountingGenerator.CALLS += 1
        return super().propose(cloud, gripper, rng)
