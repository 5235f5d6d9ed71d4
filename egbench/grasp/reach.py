"""Can a hand reach a contact set? Workspace rows matched by pairwise-distance signature, aligned rigidly (Kabsch)
with the palm facing the contact plane, and the hand's clearance of the object and the table.

Shared by the analytic IK solver (which refines the best alignments) and the dataset generator (which labels sets
by the alignment alone)."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from egbench.geometry import kabsch
from egbench.hands.gripper import Gripper
from egbench.hands.workspace import WorkspaceIndex

PALM_WEIGHT = 0.5  # Kabsch weight of the palm's virtual point against each fingertip's 1


@dataclasses.dataclass(frozen=True)
class Alignment:
    """One workspace row moved rigidly onto a contact set."""

    order: list[int]  # finger i goes to contact order[i]
    row: int  # workspace row
    T_palm_world: np.ndarray  # (4, 4)
    fit: float  # largest distance between an aligned fingertip and its contact (m)
    misfit: float  # mean ‖pad normal + surface outward normal‖: 0 when every pad pushes straight in


def pads_face(pads_world: np.ndarray, outward_world: np.ndarray, max_pad_angle_deg: float) -> bool:
    """Whether every pad normal (N, 3) pushes into its surface (outward normals (N, 3)) within ``max_pad_angle_deg``
    (90: none faces away): the one rule the IK's plans and the dataset's labels share."""
    return bool(np.all(-np.sum(pads_world * outward_world, axis=1) >= np.cos(np.deg2rad(max_pad_angle_deg))))


def contact_plane_normal(points: np.ndarray, object_centre: np.ndarray) -> np.ndarray:
    """Unit normal of the contacts' plane, pointing away from the object (and up when that is ambiguous)."""
    centred = points - points.mean(axis=0)
    if len(points) >= 3:
        n = np.linalg.svd(centred)[2][-1]
    else:
        axis = centred[0] / np.linalg.norm(centred[0])
        up = np.array([0.0, 0.0, 1.0])
        n = up - axis * (axis @ up)
        if np.linalg.norm(n) < 1e-6:
            n = np.cross(axis, [1.0, 0.0, 0.0])
    n = n / np.linalg.norm(n)
    outward = points.mean(axis=0) - object_centre
    score = n[2] + 0.5 * (n @ outward) / (np.linalg.norm(outward) + 1e-9)
    return n if score >= 0 else -n


def align_to_workspace(
    gripper: Gripper,
    index: WorkspaceIndex,
    points: np.ndarray,
    outward_normals: np.ndarray,
    n_world: np.ndarray,
    neighbours: int,
    palm_weight: float = PALM_WEIGHT,
    assignment: str = "permutations",
    palm_point: str = "palm",
) -> list[Alignment]:
    """Workspace rows aligned to the contacts by Kabsch with a virtual palm point on the contact-plane normal (which
    also fixes the free rotation of two-finger sets), weighted ``palm_weight`` against each fingertip's 1.

    ``assignment``: ``permutations``: for every assignment of contacts to fingers (N! of them), the ``neighbours``
    rows nearest in signature; ``matching``: the ``neighbours`` rows nearest in sorted signature (whatever the
    assignment), each with the one assignment that matches every finger's distances to the others with a contact's
    (a linear-sum assignment, O(N³) per row): ``neighbours`` candidates in all, not ``neighbours`` × N!.

    ``palm_point``: where the virtual point sits in the row. ``palm``: the palm origin, its goal the contacts' mean
    plus the tips' height along the approach axis on the plane normal (the approach is pulled onto the contact
    plane's normal, also where the row's own fingertips do not lie in a plane across the approach: a four-finger
    hand's thumb opposing three fingers fits no closer than ~1 cm then). ``tip_plane``: on the normal of the row's
    own fingertip plane (for N ≥ 3), through the tips' centroid, as far from it as the palm, the goal as far out on
    the contacts' plane normal: the row's fingertip plane is laid on the contacts' plane, palm side out."""
    tips = index.tips_palm
    k = min(neighbours, len(tips))
    if assignment == "matching":
        _, rows = index.sorted_tree.query(np.sort(index.signature(points)), k=k)
        rows = np.atleast_1d(rows)
        orders = [matched_order(tips[r], points) for r in rows]
        return _aligned(
            gripper, index, points, outward_normals, n_world, rows, np.array(orders), palm_weight, palm_point
        )
    # every finger order's nearest rows aligned in one batched pass (row by row the same arithmetic as a pass per
    # order, ~6 µs of numpy call overhead per order and array saved)
    perms = list(itertools.permutations(range(gripper.n_fingers)))
    targets = points[np.array(perms)]  # (N!, N, 3)
    _, rows = index.tree.query(index.signature(targets), k=k)
    rows = np.asarray(rows).reshape(len(perms), -1)
    orders = np.repeat(np.array(perms), rows.shape[1], axis=0)
    return _aligned(gripper, index, points, outward_normals, n_world, rows.ravel(), orders, palm_weight, palm_point)


def matched_order(tips: np.ndarray, points: np.ndarray) -> list[int]:
    """The assignment of contacts to fingers (finger i → contact order[i]) whose per-point sorted distances to the
    others agree best: a linear-sum assignment on (N, N) costs, ties broken by index (deterministic)."""
    from scipy.optimize import linear_sum_assignment

    def profile(p: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(p[:, None] - p[None], axis=-1)
        return np.sort(d, axis=1)[:, 1:]  # each point's distances to the others, nearest first

    cost = np.linalg.norm(profile(tips)[:, None] - profile(points)[None], axis=-1)
    fingers, contacts = linear_sum_assignment(cost)
    order = np.empty(len(tips), int)
    order[fingers] = contacts
    return order.tolist()


def _aligned(
    gripper, index, points, outward_normals, n_world, rows, orders, palm_weight, palm_point="palm"
) -> list[Alignment]:
    """Rows (K,) aligned each to the contacts in its order (K, N), as ``align_to_workspace`` describes."""
    tips, pads = index.tips_palm, index.pads_palm
    n = gripper.n_fingers
    weights = np.r_[np.ones(n), palm_weight]
    target, outward = points[orders], outward_normals[orders]  # (K, N, 3)
    heights = tips[rows].mean(axis=1) @ gripper.approach_palm
    virtual = np.zeros((len(rows), 3))
    if palm_point == "tip_plane" and n >= 3:
        centroid = tips[rows].mean(axis=1)
        normal = np.linalg.svd(tips[rows] - centroid[:, None])[2][:, -1]  # (K, 3) the row's fingertip plane
        heights = -np.sum(centroid * normal, axis=1)  # the palm origin's distance from that plane
        normal = normal * np.where(heights < 0, -1.0, 1.0)[:, None]  # towards the palm
        heights = np.abs(heights)
        virtual = centroid + heights[:, None] * normal
    source = np.concatenate([tips[rows], virtual[:, None]], axis=1)
    palm_goal = target.mean(axis=1) + heights[:, None] * n_world
    goal = np.concatenate([target, palm_goal[:, None]], axis=1)
    T = kabsch(source, goal, weights)
    R = T[:, :3, :3]
    aligned = np.einsum("kij,knj->kni", R, tips[rows]) + T[:, None, :3, 3]
    fit = np.linalg.norm(aligned - target, axis=-1).max(axis=1)
    misfit = np.linalg.norm(np.einsum("kij,knj->kni", R, pads[rows]) + outward, axis=-1).mean(axis=1)
    return [Alignment(orders[i].tolist(), int(r), T[i], float(fit[i]), float(misfit[i])) for i, r in enumerate(rows)]


def hand_clearance_penalty(
    gripper: Gripper, T_palm_world: np.ndarray, object_points: np.ndarray, actuators: np.ndarray, *clearances: float
) -> float:
    """0 when the hand is clear; else one per violation: the palm would sit in the object (an object point less than
    ``palm_clearance`` in front of it), the hand's collision shapes (as planned and as opened for the approach)
    would reach below ``table_clearance``, the approach comes from below, or (with ``approach_clearance`` > 0) a
    fingertip opened for the approach stands less than ``approach_clearance`` back from where it is planned, along
    its pad normal: a finger planned at its open stop slides along the surface during the approach and pushes the
    object. ``clearances``: (palm_clearance, table_clearance[, approach_clearance]), as ``hand_clearance_penalties``
    of one plan."""
    return float(hand_clearance_penalties(gripper, T_palm_world[None], object_points, actuators[None], *clearances)[0])


def hand_clearance_penalties(
    gripper: Gripper,
    T_palm_world: np.ndarray,
    object_points: np.ndarray,
    actuators: np.ndarray,
    *clearances: float,
    hand_palm: HandPalm | None = None,
) -> np.ndarray:
    """``hand_clearance_penalty`` of K plans at once: palm poses (K, 4, 4), actuators (K, A) → (K,); the number of
    ``hand_clearance_violations`` (same arguments) each plan has."""
    violations = hand_clearance_violations(
        gripper, T_palm_world, object_points, actuators, *clearances, hand_palm=hand_palm
    )
    return np.sum(list(violations.values()), axis=0, dtype=float)


# What the clearance rules need of the hand in its palm frame, per plan: the collision points as planned and as
# opened for the approach (K, 2C, 3), and how far each fingertip, opened, stands back from where it is planned along
# its pad normal (K, N). They depend on the actuators alone.
HandPalm = tuple[np.ndarray, np.ndarray | None]


def _hand_palm(gripper: Gripper, actuators: np.ndarray, backed_off: bool = True) -> HandPalm:
    """``HandPalm`` for actuator values (K, A); without ``backed_off`` its second part is not computed (None)."""
    K = len(actuators)
    opened = gripper.pregrasp_actuators(actuators)
    corners = gripper.collision_points_palm(np.concatenate([actuators, opened]))
    corners = corners.reshape(2, K, -1, 3).transpose(1, 0, 2, 3).reshape(K, -1, 3)
    if not backed_off:
        return corners, None
    tips, pads = gripper.fingertip_frames_palm(actuators)
    return corners, -np.sum((gripper.fingertips_palm(opened) - tips) * pads, axis=-1)


def workspace_hand_palm(gripper: Gripper, index: WorkspaceIndex, rows: np.ndarray) -> HandPalm | None:
    """``HandPalm`` of workspace rows (K,), each row's computed once per process and kept on the index: the aligned
    candidates of every contact set are workspace rows, and the same rows recur. Kept only where the gripper's rows
    come out the same whatever batch computes them (``Gripper.rows_independent``), so that what is kept is what
    computing the K rows afresh gives, bit for bit; elsewhere None (compute them with the batch)."""
    if not gripper.rows_independent:
        return None
    memo = index.hand_palm_rows
    missing = np.unique(rows if memo.known is None else rows[~memo.known[rows]])
    if len(missing):
        corners, backed_off = _hand_palm(gripper, index.actuators[missing])
        assert backed_off is not None
        known = memo.known
        if known is None:
            L = len(index.actuators)
            memo.corners = np.empty((L, *corners.shape[1:]))
            memo.backed_off = np.empty((L, *backed_off.shape[1:]))
            known = np.zeros(L, bool)
        memo.corners[missing], memo.backed_off[missing] = corners, backed_off
        known[missing] = True  # marked once its values are in
        memo.known = known
    assert memo.corners is not None and memo.backed_off is not None
    return memo.corners[rows], memo.backed_off[rows]


CLEARANCE_RULES = ("palm_in_object", "table", "from_below", "approach_clearance")


def hand_clearance_violations(
    gripper: Gripper,
    T_palm_world: np.ndarray,
    object_points: np.ndarray,
    actuators: np.ndarray,
    palm_clearance: float,
    table_clearance: float,
    approach_clearance: float = 0.0,
    hand_palm: HandPalm | None = None,
) -> dict[str, np.ndarray]:
    """Each rule of ``hand_clearance_penalties`` apart, ``CLEARANCE_RULES`` → (K,) bool, so that a diagnosis can
    say which rule refuses a plan (``approach_clearance`` all False when it is 0: not checked). ``hand_palm``: the
    hand's ``HandPalm`` for ``actuators`` where the caller has it (else computed here)."""
    R, t = T_palm_world[:, :3, :3], T_palm_world[:, :3, 3]
    approach = R @ gripper.approach_palm  # (K, 3)
    depth = np.einsum("pj,kj->kp", object_points, approach) - np.sum(t * approach, axis=1)[:, None]
    in_object = np.any(depth < palm_clearance, axis=1) if len(object_points) else np.zeros(len(R), bool)
    if hand_palm is None:
        hand_palm = _hand_palm(gripper, actuators, backed_off=approach_clearance > 0)
    corners, backed_off = hand_palm
    lowest = np.einsum("kcj,kj->kc", corners, R[:, 2]).min(axis=1) + t[:, 2]
    backed = np.zeros(len(R), bool)
    if approach_clearance > 0:
        if backed_off is None:
            raise ValueError("hand_palm without the fingertips' back-off cannot judge approach_clearance")
        backed = backed_off.min(axis=1) < approach_clearance
    return {
        "palm_in_object": in_object,
        "table": lowest < table_clearance,
        "from_below": approach[:, 2] > 0.2,
        "approach_clearance": backed,
    }
