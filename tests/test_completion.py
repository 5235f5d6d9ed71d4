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


def _seen_can(n: int = 900, height: float = 0.1) -> ObjectCloud:
    """A standing cylinder as the trial camera (above, on +x) sees it: the near side and the whole top disk."""
    rng = np.random.default_rng(3)
    side = n * 2 // 3
    angle = rng.uniform(-1.2, 1.2, side)
    side_normals = np.stack([np.cos(angle), np.sin(angle), np.zeros(side)], axis=1)
    base = np.concatenate([AXIS_XY, [0.0]])
    side_points = base + RADIUS * side_normals + np.outer(rng.uniform(0.0, height, side), [0.0, 0.0, 1.0])
    rho = RADIUS * np.sqrt(rng.uniform(0.0, 1.0, n - side))
    phi = rng.uniform(0.0, 2 * np.pi, n - side)
    top = np.stack([AXIS_XY[0] + rho * np.cos(phi), AXIS_XY[1] + rho * np.sin(phi), np.full(n - side, height)], 1)
    normals = np.concatenate([side_normals, np.tile([0.0, 0.0, 1.0], (n - side, 1))])
    return ObjectCloud(np.concatenate([side_points, top]), normals)


TUBE = 0.02  # the banana's tube radius (m)
BEND = 0.1  # its spine's radius of curvature (m), the centre of curvature at (0.5, 0)


def _seen_banana(n: int = 800) -> tuple[ObjectCloud, np.ndarray]:
    """A quarter-circle tube lying on the table, seen from its outer side and above: no vertical axis turns it onto
    itself. → (cloud, the spine's centre of curvature (3,))"""
    rng = np.random.default_rng(4)
    along = rng.uniform(0.0, np.pi / 2, n)
    around = rng.uniform(-0.2, np.pi / 2 + 0.6, n)  # from the outer side up over the top
    radial = np.stack([np.cos(along), np.sin(along), np.zeros(n)], axis=1)
    normals = np.cos(around)[:, None] * radial + np.sin(around)[:, None] * np.array([0.0, 0.0, 1.0])
    centre = np.array([0.5, 0.0, TUBE])
    return ObjectCloud(centre + BEND * radial + TUBE * normals, normals), centre


def _off_banana_m(points: np.ndarray, centre: np.ndarray) -> np.ndarray:
    q = points - centre
    along = np.clip(np.arctan2(q[:, 1], q[:, 0]), 0.0, np.pi / 2)
    spine = BEND * np.stack([np.cos(along), np.sin(along), np.zeros(len(q))], axis=1)
    return np.abs(np.linalg.norm(q - spine, axis=1) - TUBE)


def test_mirror_footprint_drops_the_mirror_image_that_lies_off_the_object():
    seen, centre = _seen_banana()
    mirrored = complete_cloud(seen, "mirror")
    assert (_off_banana_m(mirrored.points, centre) > 0.005).mean() > 0.3  # the turned banana lies beside it
    kept = complete_cloud(seen, "mirror_footprint")
    assert len(kept.points) == len(seen.points)
    assert _off_banana_m(kept.points, centre).max() < 1e-6  # none of it: only observed points are left


def test_mirror_footprint_keeps_the_far_side_under_a_seen_top():
    seen = _seen_can()
    for complete in ("mirror", "mirror_footprint"):
        both = complete_cloud(seen, complete)
        side = both.normals[:, 2] < 0.5
        far = side & (both.points[:, 0] < AXIS_XY[0] - RADIUS / 2)
        assert far.sum() > len(seen.points) / 5, complete
        assert np.allclose(np.linalg.norm(both.points[side, :2] - AXIS_XY, axis=1), RADIUS, atol=1e-3)


def test_outside_footprint_is_the_distance_past_the_seen_outline():
    from egbench.grasp.completion import outside_footprint

    square = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1], [0.05, 0.05]])
    d = outside_footprint(square, np.array([[0.05, 0.05], [0.13, 0.05], [0.05, -0.02]]))
    assert np.allclose(d, [-0.05, 0.03, 0.02])
    assert np.isinf(outside_footprint(square[:2], square[:1])).all()  # two points: no outline


BOX_CENTRE_XY = np.array([0.5, -0.05])
BOX_HALF = np.array([0.04, 0.06, 0.05])  # half extents (m): x towards the camera, y across, z up


def _seen_box_face_on(n: int = 900) -> ObjectCloud:
    """A box standing square to the camera on +x: its +x side and its top seen, no other side."""
    rng = np.random.default_rng(5)
    side = n // 2
    face = np.stack(
        [
            np.full(side, BOX_HALF[0]),
            rng.uniform(-BOX_HALF[1], BOX_HALF[1], side),
            rng.uniform(0.0, 2 * BOX_HALF[2], side),
        ],
        axis=1,
    )
    top = np.stack(
        [
            rng.uniform(-BOX_HALF[0], BOX_HALF[0], n - side),
            rng.uniform(-BOX_HALF[1], BOX_HALF[1], n - side),
            np.full(n - side, 2 * BOX_HALF[2]),
        ],
        axis=1,
    )
    points = np.concatenate([face, top]) + np.concatenate([BOX_CENTRE_XY, [0.0]])
    normals = np.concatenate([np.tile([1.0, 0.0, 0.0], (side, 1)), np.tile([0.0, 0.0, 1.0], (n - side, 1))])
    return ObjectCloud(points, normals)


def test_mirror_top_puts_a_box_seen_face_on_back_where_its_back_is():
    from egbench.grasp.completion import top_axis, vertical_axis

    seen = _seen_box_face_on()
    # one side seen: its normals' lines say nothing along x, and the estimate is pulled onto the seen side
    assert abs(vertical_axis(seen.points, seen.normals)[0] - BOX_CENTRE_XY[0]) > BOX_HALF[0] / 2
    assert np.allclose(top_axis(seen.points, seen.normals), BOX_CENTRE_XY, atol=3e-3)
    back_x = BOX_CENTRE_XY[0] - BOX_HALF[0]
    for complete, on_back in (("mirror", False), ("mirror_top", True)):
        both = complete_cloud(seen, complete)
        mirrored_side = both.normals[:, 0] < -0.5
        assert mirrored_side.sum() > len(seen.points) / 5, complete
        at_back = np.abs(both.points[mirrored_side, 0] - back_x) < 3e-3
        assert at_back.all() == on_back and at_back.any() == on_back, complete


def test_mirror_top_falls_back_to_the_normals_axis_without_a_seen_top():
    from egbench.grasp.completion import top_axis, vertical_axis

    seen = _seen_half_cylinder()  # sides only
    assert np.array_equal(top_axis(seen.points, seen.normals), vertical_axis(seen.points, seen.normals))
    assert np.allclose(top_axis(seen.points, seen.normals), AXIS_XY, atol=1e-3)
