"""A trial's recording: what ``run_trial`` returned, drawn so that the outcome and its reason read without a click.

Entities (timeline ``sim_time``, simulated seconds since the object was loaded):

- ``world/table``; ``world/object`` (its pose: the settled pose at t = 0, then every recorded frame) with, in the
  object's frame so they move with it, ``mesh`` (shaded), ``cloud`` (+ ``normals``, and ``scores``: the points a
  generator scored, coloured by score, the values kept as ``scores``, where ``propose`` returned ``Proposals`` with
  ``PointScores``), ``contacts/proposed`` (faint,
  coloured by the generator's score), ``contacts/executed`` (highlighted, labelled) and ``fingertips/targets`` and
  ``fingertips/predicted`` (per finger);
- ``world/gripper/<link>``: the semi-transparent hand from its first pose on (a red ghost at the planned pose when
  nothing was executed); ``world/fingertips/achieved`` and ``world/fingertips/error`` (target → fingertip lines);
- ``summary`` (the outcome panel), ``timeline/phase`` and ``timeline/outcome`` (state lanes),
  ``plots/{lift,touching,force}`` (with the success threshold and the fingers needed).

The recording's properties ``trial`` and ``result`` hold the stored result's fields (see ``story``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from egbench.config.presets import ProtocolSettings
from egbench.geometry import apply, invert
from egbench.hands.gripper import Gripper
from egbench.objects.asset import ObjectAsset
from egbench.results.recording import draw
from egbench.results.recording.blueprints import TIMELINE, trial_blueprint
from egbench.results.recording.story import SUCCESS, TrialStory, application_id, tell
from egbench.trial.types import FailureReason, TrialSpec

PROPOSED_SHOWN = 12  # the best-ranked proposed sets drawn
NOT_EXECUTED = "not executed"
PHASES = ["settle", "pregrasp", "approach", "close", "squeeze", "lift", "hold", NOT_EXECUTED]
PHASE_COLOURS = [0x5A6270FF, 0x8E7CC3FF, 0x4F8FE6FF, 0xE69138FF, 0xCC4125FF, 0x6AA84FFF, 0x38761DFF, 0x3C3F46FF]
OUTCOMES = [SUCCESS, *(str(r) for r in FailureReason)]


def write_recording(
    path: Path,
    spec: TrialSpec,
    gripper: Gripper,
    asset: ObjectAsset,
    result: dict[str, Any],
    failure: str | None,
) -> Path:
    """A trial's recording at ``path`` from what ``run_trial`` returned and its failure (None: success)."""
    import rerun as rr

    settings = ProtocolSettings.model_validate(spec.protocol)
    story = tell(spec, gripper, settings, result, failure)
    frames = result["trace"].frames
    T_settled = result.get("object_pose")
    if T_settled is None and frames:
        T_settled = frames[0]["object"]

    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id(spec.suite), recording_id=spec.trial_id)
    rec.save(path)
    rec.set_log_time_enabled(False)  # one timeline, simulated time: wall time would read as the trial's length
    rec.set_log_tick_enabled(False)
    rec.send_recording_name(story.name)
    for name, values in story.properties().items():
        rec.send_property(name, rr.AnyValues(**values))
    focus = np.array([*settings.placement_centre, 0.0])  # the same for every trial of the suite
    rec.send_blueprint(trial_blueprint(focus=focus, lift_height_mm=settings.lift_height * 1000))
    rec.set_time(TIMELINE, duration=0.0)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("world/table", draw.table(focus[:2]), static=True)
    rec.log(
        "summary",
        rr.TextDocument(story.markdown(_legend(story) + _score_legend(result)), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    end = frames[-1]["t"] if frames else result.get("observed_at_s")
    _log_lanes(rec, story, frames, result.get("observed_at_s"))
    _log_plot_styles(rec, story.finger_names, settings, end)
    if T_settled is not None:
        rec.set_time(TIMELINE, duration=0.0)  # the settled pose from the start: nothing drawn at the origin
        rec.log("world/object", draw.transform(T_settled))
        rec.log("world/object/mesh", draw.shaded_mesh(asset), static=True)
        _log_observation(rec, result, story, invert(T_settled))
    if frames:
        _log_frames(rec, gripper, result, frames, T_settled)
    elif result.get("plan") is not None:
        rec.set_time(TIMELINE, duration=0.0)  # a plan, not a pose the hand took: shown with the settled object
        _log_planned_hand(rec, gripper, result)
    rec.flush()
    rec.disconnect()
    return path


def _legend(story: TrialStory) -> list[tuple[str, str]]:
    return [
        ("fingers", draw.finger_legend(story.finger_names)),
        ("wire spheres", "targets (the executed contacts); small dark dots: the fingertips the IK solver predicted"),
        ("dots and thin lines", "the fingertips now, joined to their targets"),
        ("white loop", "the executed (or planned) set; faint loops: other proposed sets, coloured by score"),
        ("blue points", "the observed cloud, in the object's frame"),
    ]


def _score_legend(result: dict[str, Any]) -> list[tuple[str, str]]:
    scored = result.get("point_scores")
    if scored is None:
        return []
    return [("coloured points", f"the generator's {scored.label} per point, lowest purple to highest yellow")]


def _log_lanes(rec, story: TrialStory, frames: list[dict[str, Any]], observed_at: float | None) -> None:
    """Phase lanes (a state only where it changes) and the outcome across the whole trial; a trial that executed
    nothing ends with "not executed" where it was observed and planned."""
    import rerun as rr

    rec.log("timeline/phase", rr.StateConfiguration(values=PHASES, colors=PHASE_COLOURS), static=True)
    rec.log(
        "timeline/outcome",
        rr.StateConfiguration(values=OUTCOMES, colors=[0x38A84FFF if o == SUCCESS else 0xD9453BFF for o in OUTCOMES]),
        static=True,
    )
    rec.log("timeline/outcome", rr.StateChange(state=story.outcome))
    rec.log("timeline/phase", rr.StateChange(state="settle"))
    last = "settle"
    for frame in frames:
        if frame["phase"] != last:
            rec.set_time(TIMELINE, duration=frame["t"])
            rec.log("timeline/phase", rr.StateChange(state=frame["phase"]))
            last = frame["phase"]
    end = frames[-1]["t"] if frames else observed_at
    if not frames and observed_at is not None:
        rec.set_time(TIMELINE, duration=observed_at)
        rec.log("timeline/phase", rr.StateChange(state=NOT_EXECUTED))
    if end is not None:
        rec.set_time(TIMELINE, duration=end)
        rec.log("timeline/outcome", rr.StateChange(state=story.outcome))
    rec.set_time(TIMELINE, duration=0.0)


def _log_observation(rec, result: dict[str, Any], story: TrialStory, T_world_object: np.ndarray) -> None:
    """The cloud, the contact sets and the plan's fingertips, in the object's frame (seen with it settled)."""
    import rerun as rr

    R = T_world_object[:3, :3]
    cloud = result.get("cloud")
    if cloud is not None and len(cloud.points):
        rec.log(
            "world/object/cloud",
            rr.Points3D(apply(T_world_object, cloud.points), radii=0.0005, colors=[draw.CLOUD_COLOUR]),
            static=True,
        )
        every = max(1, len(cloud.points) // 64)
        rec.log(
            "world/object/cloud/normals",
            rr.Arrows3D(
                origins=apply(T_world_object, cloud.points[::every]),
                vectors=cloud.normals[::every] @ R.T * 0.006,
                radii=0.0002,
                colors=[[110, 190, 235, 120]],
            ),
            static=True,
        )
    scored = result.get("point_scores")
    if scored is not None and len(scored.points):
        values = np.asarray(scored.scores, float)
        finite = np.isfinite(values)
        lo, hi = (values[finite].min(), values[finite].max()) if finite.any() else (0.0, 1.0)
        rec.log(
            "world/object/cloud/scores",
            rr.Points3D(
                apply(T_world_object, scored.points),
                radii=0.0011,
                colors=draw.score_colours((values - lo) / max(hi - lo, 1e-12), alpha=255),
            ),
            rr.AnyValues(scores=values, label=[scored.label]),
            static=True,
        )
    sets = result.get("sets") or []
    executed = result.get("executed")
    shown = sets[:PROPOSED_SHOWN]
    if shown:
        scores = np.array([s.score for s in shown], float)
        colours = draw.score_colours(scores, alpha=150)
        loops = [apply(T_world_object, np.vstack([s.points, s.points[:1]])) for s in shown]
        rec.log(
            "world/object/contacts/proposed",
            rr.LineStrips3D(
                loops,
                radii=0.0003,
                colors=colours,
                labels=[f"proposed #{i}: score {s.score:.2f}" for i, s in enumerate(shown)],
                show_labels=False,
            ),
            static=True,
        )
        points = np.vstack([apply(T_world_object, s.points) for s in shown])
        rec.log(
            "world/object/contacts/proposed/points",
            rr.Points3D(points, radii=0.0012, colors=np.repeat(colours, [len(s.points) for s in shown], axis=0)),
            static=True,
        )
    if executed is not None:
        rank = next((i for i, s in enumerate(sets) if s is executed), None)
        ran = result.get("outcome") is not None
        label = ("executed" if ran else "planned") + ("" if rank is None else f" #{rank} of {len(sets)}")
        label += "" if ran else " (not executed)"
        rec.log(
            "world/object/contacts/executed",
            rr.LineStrips3D(
                [apply(T_world_object, np.vstack([executed.points, executed.points[:1]]))],
                radii=0.0009,
                colors=[draw.EXECUTED_COLOUR],
                labels=[label],
                show_labels=True,
            ),
            static=True,
        )
        rec.log(
            "world/object/contacts/executed/normals",
            rr.Arrows3D(
                origins=apply(T_world_object, executed.points),
                vectors=executed.normals @ R.T * 0.015,
                radii=0.0005,
                colors=[draw.EXECUTED_COLOUR],
            ),
            static=True,
        )
    plan = result.get("plan")
    if plan is not None:
        names = story.finger_names
        n = len(plan.targets_world)
        rec.log(
            "world/object/fingertips/targets",
            rr.Ellipsoids3D(
                centers=apply(T_world_object, plan.targets_world),
                half_sizes=[[0.005] * 3] * n,
                colors=[draw.finger_colour(i) for i in range(n)],
                fill_mode="TransparentFillMajorWireframe",
                line_radii=0.0003,
                labels=names[:n],  # the legend says these are the targets
                show_labels=True,
            ),
            static=True,
        )
        rec.log(
            "world/object/fingertips/predicted",
            rr.Points3D(
                apply(T_world_object, plan.predicted_tips_world),
                radii=0.0018,
                colors=[draw.finger_colour(i, shade=0.55) for i in range(n)],
                labels=[f"{names[i]} predicted ({plan.residual_per_finger[i] * 1000:.1f} mm off)" for i in range(n)],
                show_labels=False,
            ),
            static=True,
        )


def _log_plot_styles(rec, names: list[str], settings: ProtocolSettings, end: float | None) -> None:
    """Series names (with units) and colours, and the success threshold and the fingers needed as lines across
    the whole trial."""
    import rerun as rr

    need = min(settings.min_fingers, len(names))
    threshold_mm = settings.success_height * 1000
    rec.log("plots/lift/object", rr.SeriesLines(colors=[[230, 200, 120]], names=["object lift (mm)"]), static=True)
    rec.log(
        "plots/lift/threshold",
        rr.SeriesLines(colors=[[220, 70, 60]], names=[f"success ≥ {threshold_mm:.0f} mm"]),
        static=True,
    )
    rec.log("plots/touching/fingers", rr.SeriesLines(colors=[[120, 200, 240]], names=["touching"]), static=True)
    rec.log("plots/touching/needed", rr.SeriesLines(colors=[[220, 70, 60]], names=[f"needed ({need})"]), static=True)
    for i, name in enumerate(names):
        colour = draw.finger_colour(i)
        rec.log(f"plots/force/{name}", rr.SeriesLines(colors=[colour], names=[f"{name} (N)"]), static=True)
    for t in (0.0, end) if end else ():
        rec.set_time(TIMELINE, duration=t)
        rec.log("plots/lift/threshold", rr.Scalars(threshold_mm))
        rec.log("plots/touching/needed", rr.Scalars(float(need)))


def _log_frames(
    rec, gripper: Gripper, result: dict[str, Any], frames: list[dict[str, Any]], T_settled: np.ndarray
) -> None:
    """The executed trial frame by frame, as columns (one call per entity, not per frame): object and hand poses,
    fingertips against their targets, the plots."""
    import rerun as rr

    names = [f.name for f in gripper.spec.fingers]
    n, k = len(names), len(frames)
    colours = [draw.finger_colour(i) for i in range(n)]
    times = [rr.TimeColumn(TIMELINE, duration=[f["t"] for f in frames])]

    def send(entity: str, columns) -> None:
        rec.send_columns(entity, indexes=times, columns=columns)

    rec.set_time(TIMELINE, duration=frames[0]["t"])  # the hand appears with its first pose, never at the origin
    for suffix, shape in draw.gripper_shapes(gripper):
        rec.log(f"world/gripper/{suffix}", shape)
    send("world/object", draw.transform_columns(np.stack([f["object"] for f in frames])))
    for link in frames[0]["links"]:
        send(f"world/gripper/{link}", draw.transform_columns(np.stack([f["links"][link] for f in frames])))

    tips = np.stack([f["tips"] for f in frames])  # (K, N, 3)
    static = {"colors": colours, "radii": 0.0025, "show_labels": False}
    rec.log(
        "world/fingertips/achieved", rr.Points3D.from_fields(labels=[f"{m} now" for m in names], **static), static=True
    )
    send("world/fingertips/achieved", rr.Points3D.columns(positions=tips.reshape(-1, 3)).partition([n] * k))
    plan = result.get("plan")
    if plan is not None:
        targets_local = apply(invert(T_settled), plan.targets_world)
        targets = np.stack([apply(f["object"], targets_local) for f in frames])  # moving with the object
        errors = np.linalg.norm(tips - targets, axis=2) * 1000
        rec.log(
            "world/fingertips/error",
            rr.LineStrips3D.from_fields(colors=colours, radii=0.0005, show_labels=False),
            static=True,
        )
        send(
            "world/fingertips/error",
            rr.LineStrips3D.columns(
                strips=np.stack([targets, tips], axis=2).reshape(-1, 2, 3),
                labels=[f"{names[i]}: {e[i]:.1f} mm from target" for e in errors for i in range(n)],
            ).partition([n] * k),
        )
    send("plots/lift/object", rr.Scalars.columns(scalars=[f["object_height"] * 1000 for f in frames]))
    send("plots/touching/fingers", rr.Scalars.columns(scalars=[float(f["fingers_touching"]) for f in frames]))
    if all(f.get("force") is not None for f in frames):
        force = np.stack([f["force"] for f in frames])
        for i, name in enumerate(names):
            send(f"plots/force/{name}", rr.Scalars.columns(scalars=force[:, i]))


def _log_planned_hand(rec, gripper: Gripper, result: dict[str, Any]) -> None:
    """A plan that never ran: the hand as a ghost where the solver put it, lines from each target to the fingertip
    it predicted."""
    import rerun as rr

    plan = result["plan"]
    names = [f.name for f in gripper.spec.fingers]
    n = len(names)
    T_world_root = plan.T_palm_world @ invert(gripper.T_palm_root)
    frames = gripper.link_transforms(np.asarray(plan.actuators, float)[None])
    for link, T in frames.items():
        rec.log(f"world/gripper/{link}", draw.transform(T_world_root @ T[0]))
    for suffix, shape in draw.gripper_shapes(gripper, draw.GHOST_COLOUR):
        rec.log(f"world/gripper/{suffix}", shape)
    residual = plan.residual_per_finger * 1000
    rec.log(
        "world/fingertips/error",
        rr.LineStrips3D(
            [[plan.targets_world[i], plan.predicted_tips_world[i]] for i in range(n)],
            radii=0.0005,
            colors=[draw.finger_colour(i) for i in range(n)],
            labels=[f"{names[i]}: predicted {residual[i]:.1f} mm from target" for i in range(n)],
            show_labels=False,
        ),
    )
