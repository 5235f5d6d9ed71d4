"""Completing an observed cloud with its unseen side (``complete: mirror``), as the generators use it: a camera on +x
sees half of a standing cylinder; the parallel jaw's only good grasp of it is across the axis, on both halves."""

from __future__ import annotations

import numpy as np
import pytest

from egbench.grasp.completion import complete_cloud
from egbench.grasp.metrics import gqs
from egbench.interfaces import ObjectCloud

AXIS_XY = np.array([0.5, 0.1])
RADIUS = 0.03


def _seen_half_cylinder(n: int = 600) -> ObjectCloud:
    rng = np.random.default_rng(3)
    angle = rng.uniform(-1.0, 1.0, n)  # the part of the side facing +x (the camera) seen at a usable angle
    height = rng.uniform(0.0, 0.1, n)
    normals = np.stack([np.cos(angle), np.sin(angle), np.zeros(n)], axis=1)
    points = np.concatenate([AXIS_XY, [0.0]]) + RADIUS * normals + np.stack([0 * height, 0 * height, height], 1)
    return ObjectCloud(points, normals)


def test_mirror_adds_the_far_side_on_the_surface_and_none_leaves_the_cloud_alone():
    seen = _seen_half_cylinder()
    assert complete_cloud(seen, "none") is seen
    both = complete_cloud(seen, "mirror")
    assert len(both.points) == len(seen.points)
    far = both.points[:, 0] < AXIS_XY[0] - RADIUS / 2
    assert far.sum() > len(seen.points) / 5  # the side the camera does not see
    assert np.allclose(np.linalg.norm(both.points[:, :2] - AXIS_XY, axis=1), RADIUS, atol=1e-3)


@pytest.mark.parametrize("complete", ["none", "mirror"])
def test_the_random_generators_sets_reach_the_far_side_only_when_completed(complete):
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_random.generator import RandomConfig, RandomContactGenerator

    gripper = gripper_by_name_or_folder("parallel_jaw")
    generator = RandomContactGenerator(RandomConfig(candidates=4096, complete=complete))
    sets = generator.propose(_seen_half_cylinder(), gripper, np.random.default_rng(0))
    assert sets
    points = np.stack([s.points for s in sets])
    normals = np.stack([s.normals for s in sets])
    on_far_side = (points[..., 0] < AXIS_XY[0] - RADIUS / 2).any(axis=1)
    best = gqs(points[:1], normals[:1], np.concatenate([AXIS_XY, [0.05]]), 0.06)[0]  # about the true axis
    if complete == "mirror":
        assert on_far_side.all() and best > 0.9  # across the axis: force closure
    else:
        assert not on_far_side.any() and best < 0.6  # the seen arc has no opposed normals


def test_the_completion_option_keeps_earlier_random_trial_ids():
    from egbench_random.generator import RandomConfig

    assert "complete" not in RandomConfig().model_dump()  # the dump a trial id hashes
    assert RandomConfig(complete="mirror").model_dump()["complete"] == "mirror"


def test_the_plugin_kit_holds_a_completing_generators_contacts_to_the_cloud_it_planned_on():
    from egbench.interfaces import ContactSet
    from egbench.plugin_checks import check_contact_generator
    from egbench_random.generator import RandomConfig, RandomContactGenerator

    mirror = RandomConfig(candidates=4096, complete="mirror")
    check_contact_generator(RandomContactGenerator(mirror), ["parallel_jaw"])  # off the observed side, on its own

    class Adrift(RandomContactGenerator):
        def propose(self, cloud, gripper, rng):
            return [
                ContactSet(s.points + np.array([0.0, 0.0, 0.03]), s.normals, s.score)
                for s in super().propose(cloud, gripper, rng)
            ]

    with pytest.raises(AssertionError, match=r"a contact is \d+\.\d mm from the cloud it planned on \(input_cloud\)"):
        check_contact_generator(Adrift(mirror), ["parallel_jaw"])
