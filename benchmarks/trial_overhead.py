"""Trial overhead: egbench's trial path against a bare MuJoCo script doing the same physics and renders.

    python benchmarks/trial_overhead.py [--trials N] [--gripper NAME] [--warmup K] [--repeat R]

Three passes per trial, all in this process:

1. **timed** — ``WorkerContext.run(spec, out_dir=None, record=False)``, the real code path. A handful of
   single-call probes (scene.load_object, the camera's binding to a new model, its render, observe_points,
   estimate_normals, farthest_point_sampling) split the phases further; they cost ~1 µs per call, a few
   calls per trial. One probe sits in the step loop: the time inside each ``mj_step`` call (two clock reads,
   under 1 µs a call), which splits execute into physics and the Python around it.
2. **capture** — the same spec again with ``mujoco`` behind a tap on that scene, logging every mj_step /
   mj_forward call with the state and controls it was given. The capture pass is checked to reproduce the
   timed trial (same outcome, same step count); it is never timed.
3. **bare** — the capture replayed on the same compiled ``scene.model`` with a fresh MjData: the same
   mj_step calls (same ``nstep`` each, same controls, state set only where egbench teleported it) and one
   render at the camera resolution read as depth and segmentation (a GL context and render context made
   outside the timing). The replay is bit-for-bit the trial's trajectory (checked), so contacts and solver work
   are the same.

overhead ratio = egbench (settle + observe + execute) / bare (same steps + the same images); goal ≤ 1.10.
propose and ik have no bare equivalent: they are the algorithm under test and are reported on their own.
Run on demand, never in CI.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import defaultdict
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

import mujoco
import numpy as np

import egbench.trial.execute as egexecute
import egbench.trial.observe as egobserve
from egbench.config.presets import ProtocolSettings
from egbench.config.suite import expand, load_suite
from egbench.geometry import interpolate_poses, make_transform
from egbench.registry import Registry
from egbench.results.workers import WorkerContext
from egbench.trial.judge import fingers_touching
from egbench.trial.trace import Trace
from egbench.trial.types import TrialResult, TrialSpec
from egbench_mujoco.camera import DepthSegmentationCamera
from egbench_mujoco.simulator import MujocoScene

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "suites" / "quickstart.yaml"
PHASES = ("settle", "observe", "propose", "ik", "execute")
SIM_PHASES = ("settle", "observe", "execute")
GOAL = 1.10
INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
PHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS


# --- pass 1: probes on single calls of the real path --------------------------------------------------------
class Probes:
    """Seconds spent in a few once-per-trial calls, patched in for the timed pass only."""

    def __init__(self) -> None:
        self.s: dict[str, float] = defaultdict(float)
        self.count: dict[str, int] = defaultdict(int)
        self.rebuilt = False
        self.points_seen = 0
        self.observed = False

    def wrap(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.s[name] += time.perf_counter() - t0
                self.count[name] += 1

        return wrapper

    @contextmanager
    def installed(self):
        orig_load, orig_observe = MujocoScene.load_object, MujocoScene.observe_points
        orig_step = MujocoScene._engine_step
        orig_bind, orig_render = DepthSegmentationCamera.bind, DepthSegmentationCamera.render
        orig_normals, orig_fps = egobserve.estimate_normals, egobserve.farthest_point_sampling
        probes = self

        def load_object(scene, asset):
            probes.rebuilt = asset is not scene.asset
            return probes.wrap("load_object", orig_load)(scene, asset)

        def observe_points(scene):
            points, eye = probes.wrap("observe_points", orig_observe)(scene)
            probes.points_seen = len(points)
            probes.observed = True
            return points, eye

        def engine_step(scene, n):
            # the physics steps after the observation are execute's (planning steps none)
            t0 = time.perf_counter()
            orig_step(scene, n)
            probes.s["mj_step_execute" if probes.observed else "mj_step_settle"] += time.perf_counter() - t0

        MujocoScene.load_object = load_object
        MujocoScene.observe_points, MujocoScene._engine_step = observe_points, engine_step
        DepthSegmentationCamera.bind = self.wrap("renderer_create", orig_bind)
        DepthSegmentationCamera.render = self.wrap("render", orig_render)
        egobserve.estimate_normals = self.wrap("normals", orig_normals)
        egobserve.farthest_point_sampling = self.wrap("fps", orig_fps)
        try:
            yield self
        finally:
            MujocoScene.load_object = orig_load
            MujocoScene.observe_points, MujocoScene._engine_step = orig_observe, orig_step
            DepthSegmentationCamera.bind, DepthSegmentationCamera.render = orig_bind, orig_render
            egobserve.estimate_normals, egobserve.farthest_point_sampling = orig_normals, orig_fps


# --- pass 2: the mujoco calls of one trial ------------------------------------------------------------------
@dataclass
class Capture:
    """Every mj_step call of a trial: nstep, controls, and the full state where egbench set it by hand."""

    nstep: list[int] = field(default_factory=list)
    ctrl: list[np.ndarray] = field(default_factory=list)
    mocap_pos: list[np.ndarray] = field(default_factory=list)
    mocap_quat: list[np.ndarray] = field(default_factory=list)
    teleport: dict[int, np.ndarray] = field(default_factory=dict)  # step index → state to set first
    forwards_before: dict[int, int] = field(default_factory=dict)  # step index → mj_forward calls before it
    observe_at: int | None = None  # steps taken before the observation renders
    final_qpos: np.ndarray | None = None


class MujocoTap:
    """Stands in for the ``mujoco`` module on one scene; logs mj_step / mj_forward, forwards the rest."""

    def __init__(self, capture: Capture):
        self._cap = capture
        self._last_physics: np.ndarray | None = None
        self._forwards = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(mujoco, name)

    def _state(self, m, d, sig) -> np.ndarray:
        buf = np.empty(mujoco.mj_stateSize(m, sig))
        mujoco.mj_getState(m, d, buf, sig)
        return buf

    def mj_forward(self, m, d) -> None:
        self._forwards += 1
        mujoco.mj_forward(m, d)

    def mj_step(self, m, d, nstep: int = 1) -> None:
        cap, i = self._cap, len(self._cap.nstep)
        physics = self._state(m, d, PHYSICS)
        if self._last_physics is None or not np.array_equal(physics, self._last_physics):
            cap.teleport[i] = self._state(m, d, INTEGRATION)
            cap.forwards_before[i] = self._forwards
        self._forwards = 0
        cap.nstep.append(int(nstep))
        cap.ctrl.append(d.ctrl.copy())
        cap.mocap_pos.append(d.mocap_pos.copy())
        cap.mocap_quat.append(d.mocap_quat.copy())
        mujoco.mj_step(m, d, nstep=nstep)
        self._last_physics = self._state(m, d, PHYSICS)
        cap.final_qpos = d.qpos.copy()


def capture_trial(ctx: WorkerContext, scene: MujocoScene, spec: TrialSpec) -> tuple[Capture, TrialResult]:
    cap = Capture()
    orig_observe = scene.observe_points

    def observe_points():
        cap.observe_at = len(cap.nstep)
        return orig_observe()

    scene._mj, scene.observe_points = MujocoTap(cap), observe_points
    try:
        result = ctx.run(spec, out_dir=None, record=False)
    finally:
        scene._mj = mujoco
        del scene.observe_points
    return cap, result


# --- pass 3: the bare script --------------------------------------------------------------------------------
class Bare:
    """Plain mujoco: one MjData and one render context per compiled model (one GL context, made outside any timing),
    replaying a Capture. Its observation is one render read as depth and segmentation, the least plain MuJoCo does
    for the two images: the depth buffer turned into metres, the segmentation colours into geom ids."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.model = self.data = self.context = None
        self.gl = mujoco.GLContext(width, height)
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.rgb = np.empty((height, width, 3), np.uint8)
        self.depth = np.empty((height, width), np.float32)

    def use(self, model) -> None:
        if model is self.model:
            return
        self.close()
        self.model, self.data = model, mujoco.MjData(model)
        self.gl.make_current()
        self.context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.context)
        self.context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model, maxgeom=max(1000, 4 * model.ngeom))
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = model.camera("observer").id
        self.option = mujoco.MjvOption()
        self._render()  # upload the meshes, outside any timing

    def _render(self) -> tuple[np.ndarray, np.ndarray]:
        m, scene = self.model, self.scene
        mujoco.mjv_updateScene(m, self.data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL.value, scene)
        scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        mujoco.mjr_render(self.rect, scene, self.context)
        mujoco.mjr_readPixels(self.rgb, self.depth, self.rect, self.context)
        far, near = np.float32(m.vis.map.zfar * m.stat.extent), np.float32(m.vis.map.znear * m.stat.extent)
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        depth = (d / (self.depth.astype(np.float64) + c)).astype(np.float32)[::-1]
        rgb = self.rgb.astype(np.uint32)
        segment = rgb[..., 0] + (rgb[..., 1] << 8) + (rgb[..., 2] << 16)
        lookup = np.full((scene.ngeom + 1, 2), -1, np.int32)
        for geom in scene.geoms[: scene.ngeom]:
            if geom.segid != -1:
                lookup[geom.segid + 1] = (geom.objid, geom.objtype)
        return depth, lookup[segment][::-1]

    def _steps(self, cap: Capture, start: int, stop: int) -> None:
        m, d = self.model, self.data
        for i in range(start, stop):
            state = cap.teleport.get(i)
            if state is not None:
                mujoco.mj_setState(m, d, state, INTEGRATION)
                for _ in range(cap.forwards_before[i]):
                    mujoco.mj_forward(m, d)
            d.ctrl[:] = cap.ctrl[i]
            d.mocap_pos[:] = cap.mocap_pos[i]
            d.mocap_quat[:] = cap.mocap_quat[i]
            mujoco.mj_step(m, d, nstep=cap.nstep[i])

    def replay(self, cap: Capture) -> dict[str, Any]:
        split = len(cap.nstep) if cap.observe_at is None else cap.observe_at
        t0 = time.perf_counter()
        self._steps(cap, 0, split)
        t1 = time.perf_counter()
        seg = None
        if cap.observe_at is not None:
            _, seg = self._render()
        t2 = time.perf_counter()
        self._steps(cap, split, len(cap.nstep))
        t3 = time.perf_counter()
        obj = self.model.geom("object_visual").id  # what the camera sees (the hull is in a hidden group)
        pixels = (
            0 if seg is None else int(((seg[..., 0] == obj) & (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM))).sum())
        )
        qpos_err = float(np.abs(self.data.qpos - cap.final_qpos).max()) if cap.final_qpos is not None else 0.0
        return {
            "settle": t1 - t0,
            "observe": t2 - t1,
            "execute": t3 - t2,
            "settle_steps": sum(cap.nstep[:split]),
            "execute_steps": sum(cap.nstep[split:]),
            "execute_calls": len(cap.nstep) - split,
            "object_pixels": pixels,
            "replay_qpos_err": qpos_err,
        }

    def close(self) -> None:
        if self.context is not None:
            self.gl.make_current()
            self.context.free()
        self.model = self.data = self.context = None


# --- per-tick costs of the _drive loop, measured in isolation -----------------------------------------------
def per_call_us(fn: Callable[[], Any], n: int = 200, repeat: int = 5) -> float:
    """Best of ``repeat`` means over ``n`` calls (the least disturbed by other load on the machine)."""
    fn()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def interleaved_step_us(scene: MujocoScene, steps: int = 2000, repeat: int = 3) -> dict[str, float]:
    """µs inside one mj_step from a resting copy of the scene's state, alone in a loop, and with what a moving-wrist
    step has between its physics steps (one slerp of a tick's path) or a streaming numpy pass over 1.6 MB between:
    whether Python between the steps makes the steps themselves slower, and whether it is the data it touches."""
    m = scene.model
    T0, T1 = np.eye(4), make_transform(np.eye(3), np.array([0.1, 0.0, 0.0]))
    fractions = np.arange(1, 6) / 5
    junk = np.ones(200_000)
    between = {
        "alone": lambda: None,
        "a slerp between": lambda: interpolate_poses(T0, T1, fractions),
        "1.6 MB of numpy between": junk.sum,
    }
    best = dict.fromkeys(between, float("inf"))
    for _ in range(repeat):
        for name, work in between.items():
            d = mujoco.MjData(m)
            d.qpos[:] = scene.data.qpos
            mujoco.mj_forward(m, d)
            inside = 0.0
            for _ in range(steps):
                work()
                t0 = time.perf_counter()
                mujoco.mj_step(m, d)
                inside += time.perf_counter() - t0
            best[name] = min(best[name], inside / steps * 1e6)
    return best


def tick_costs(scene: MujocoScene, settings: ProtocolSettings) -> dict[str, float]:
    """µs per call of what ``_drive`` does each tick besides stepping (the scene is left reset)."""
    T0 = scene.object_pose()  # any two poses will do
    T1 = T0.copy()
    T1[:3, 3] += 0.05
    T1[:3, :3] = T1[:3, :3] @ np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    q = scene.gripper.open_actuators
    trace_off = Trace(scene, scene.asset, None)
    trace_on = Trace(scene, scene.asset, 0.0)  # a frame on every call
    fractions = egexecute._fractions(settings.approach_s, settings)
    out = {
        "interpolate_pose": per_call_us(lambda: interpolate_poses(T0, T1, fractions)) / len(fractions),
        "command": per_call_us(lambda: scene.command(T0, q)),
        "record_off": per_call_us(lambda: trace_off.maybe_record("x")),
        "record_on": per_call_us(lambda: trace_on.maybe_record("x")),
        "touching": per_call_us(lambda: fingers_touching(scene)),
    }
    # The whole tick loop with only the engine's mj_step switched off: its pure-Python cost per tick, the wrist's
    # path between ticks (WristPath.poses) and the mocap move before every physics step included.
    ticks = 100
    duration = ticks * settings.control_dt
    path = interpolate_poses(T0, T1, np.linspace(0, 1, ticks))
    scene._engine_step = lambda n: None
    try:
        out["drive_slerp"] = (
            per_call_us(lambda: egexecute._ramp(scene, duration, settings, path, None, trace_off, "x", (T1, q)), n=1)
            / ticks
        )
        # A segment where nothing changes is one command and one step call.
        out["drive_fixed"] = (
            per_call_us(lambda: egexecute._ramp(scene, duration, settings, None, None, trace_off, "x", (T1, q)), n=1)
            / ticks
        )
    finally:
        del scene._engine_step
    mujoco.mj_resetData(scene.model, scene.data)
    return out


# --- driver -------------------------------------------------------------------------------------------------
def pick_specs(gripper: str, n: int, warmup: int) -> tuple[list[TrialSpec], list[TrialSpec]]:
    # MuJoCo trials only: the bare script is MuJoCo (the quickstart also runs PyBullet and SAPIEN).
    specs = [
        s for s in expand(load_suite(SUITE), Registry.default()) if s.gripper == gripper and s.simulator == "mujoco"
    ]
    if not specs:
        sys.exit(f"no quickstart trial uses gripper {gripper!r}")
    # run_suite's order: trials that share a scene run together.
    specs.sort(
        key=lambda s: (s.simulator, s.gripper, s.object_set, s.object_name, s.generator, s.ik_solver, s.trial_index)
    )
    timed = specs[:n]
    # Warm-up trials on another object, so the first timed trial still pays its model rebuild as in a suite.
    others = [s for s in reversed(specs) if s.object_name != timed[0].object_name] or specs[::-1]
    return timed, others[:warmup]


def _sim_seconds(result: TrialResult) -> float:
    return sum(result.timings_s.get(p, 0.0) for p in SIM_PHASES)


def ms(seconds: float) -> str:
    return f"{seconds * 1e3:9.1f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=6, help="quickstart trials to time (default 6)")
    parser.add_argument("--gripper", default="barrett_bh8_280", help="quickstart gripper (default barrett_bh8_280)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed trials first (imports, GL start-up)")
    parser.add_argument("--repeat", type=int, default=3, help="passes of each kind, the fastest kept (default 3)")
    args = parser.parse_args(argv)
    if args.trials < 1 or args.repeat < 1:
        parser.error("--trials and --repeat must be at least 1")

    timed, warm = pick_specs(args.gripper, args.trials, args.warmup)
    ctx = WorkerContext(Registry.default())
    camera = timed[0].protocol["camera"]
    bare = Bare(camera["width"], camera["height"])
    rows: list[dict[str, Any]] = []
    mismatches: list[str] = []
    scene: MujocoScene | None = None
    # Each pass `--repeat` times, the least disturbed kept (the same trial gives the same steps every time, checked):
    # the timed trials as a sequence after the warm-up, so each repeat rebuilds where the first did; each trial's
    # capture (a trial's trajectory does not depend on what the scene ran before) replayed as often.
    for repeat in range(args.repeat):
        for spec in warm:
            ctx.run(spec, out_dir=None, record=False)
        for i, spec in enumerate(timed):
            probes = Probes()
            with probes.installed():
                t0 = time.perf_counter()
                result = ctx.run(spec, out_dir=None, record=False)
                wall = time.perf_counter() - t0
            if result.details.get("error"):
                sys.exit(f"{result.trial_id}: {result.details['error']}")
            row = {"spec": spec, "result": result, "wall": wall, "probes": probes}
            if repeat == 0:
                rows.append(row)
                continue
            first = rows[i]["result"]
            if (result.failure, result.details.get("sim_steps")) != (first.failure, first.details.get("sim_steps")):
                mismatches.append(f"{spec.object_name}#{spec.trial_index} (repeat {repeat})")
            elif _sim_seconds(result) < _sim_seconds(first):
                rows[i].update(row)
    for row in rows:
        spec, result = row["spec"], row["result"]
        scene = next(v for k, v in ctx._cache.items() if k[0] == "scene")
        cap, again = capture_trial(ctx, scene, spec)
        same = (again.failure, again.details.get("sim_steps")) == (result.failure, result.details.get("sim_steps"))
        bare.use(scene.model)
        replays = [bare.replay(cap) for _ in range(args.repeat)]
        row["bare"] = {**replays[0], **{p: min(r[p] for r in replays) for p in SIM_PHASES}}
        if not same or row["bare"]["execute_steps"] != result.details.get("sim_steps", 0):
            mismatches.append(f"{spec.object_name}#{spec.trial_index}")

    # ---- report --------------------------------------------------------------------------------------------
    n = len(rows)
    settings = ProtocolSettings.model_validate(timed[0].protocol)
    egb = {p: sum(r["result"].timings_s.get(p, 0.0) for r in rows) for p in PHASES}
    bar = {p: sum(r["bare"][p] for r in rows) for p in SIM_PHASES}
    probe = defaultdict(float)
    for r in rows:
        for k, v in r["probes"].s.items():
            probe[k] += v
    rebuilt = [r for r in rows if r["probes"].rebuilt]
    total = sum(egb.values())
    sim_egb, sim_bare = sum(egb[p] for p in SIM_PHASES), sum(bar.values())
    ratio = sim_egb / sim_bare
    one_off = sum(r["probes"].s["load_object"] + r["probes"].s["renderer_create"] for r in rebuilt)
    ratio_steady = (sim_egb - one_off) / sim_bare
    exec_calls = sum(r["bare"]["execute_calls"] for r in rows)
    executed = sum(1 for r in rows if "execute" in r["result"].timings_s)

    print(
        f"egbench trial overhead — quickstart, gripper {args.gripper}, {n} trials "
        f"(+{len(warm)} warm-up), MUJOCO_GL={os.environ.get('MUJOCO_GL')}, mujoco {mujoco.__version__}"
    )
    print()
    print("per trial (ms)          outcome          steps  settle observe propose      ik execute  | bare sim")
    for r in rows:
        s, res, b = r["spec"], r["result"], r["bare"]
        t = res.timings_s
        name = f"{s.object_name}#{s.trial_index}" + (" *" if r["probes"].rebuilt else "")
        cells = "".join(f"{t.get(p, 0.0) * 1e3:8.1f}" for p in PHASES)
        bare_ms = (b["settle"] + b["observe"] + b["execute"]) * 1e3
        steps = b["settle_steps"] + b["execute_steps"]
        print(f"  {name:<22}{res.failure or 'success':<15}{steps:>7}{cells}  |{bare_ms:8.1f}")
    print("  (* object changed: MjSpec recompiled in settle, the camera bound to the new model in observe)")
    print()
    print(f"mean per trial (ms)  {'egbench':>9} {'bare':>9} {'extra':>9}  {'ratio':>6}  share of egbench total")
    for p in PHASES:
        share = f"{egb[p] / total * 100:5.1f}%"
        if p in SIM_PHASES:
            line = f"{ms(egb[p] / n)} {ms(bar[p] / n)} {ms((egb[p] - bar[p]) / n)}  {egb[p] / max(bar[p], 1e-12):6.2f}"
        else:
            line = f"{ms(egb[p] / n)} {'—':>9} {'—':>9}  {'':>6}"
        print(f"  {p:<18} {line}  {share}")
    print(
        f"  {'settle+obs+exec':<18} {ms(sim_egb / n)} {ms(sim_bare / n)} {ms((sim_egb - sim_bare) / n)}  {ratio:6.2f}"
    )
    print(f"  {'propose+ik':<18} {ms((egb['propose'] + egb['ik']) / n)}   (the algorithm under test: no bare part)")
    print(f"  {'total (timings_s)':<18} {ms(total / n)}")
    harness = sum(r["wall"] - sum(r["result"].timings_s.values()) for r in rows)
    print(
        f"  {'run() wall':<18} {ms(sum(r['wall'] for r in rows) / n)}   (+{harness / n * 1e3:.1f} outside the phases)"
    )
    print()
    verdict = "meets" if ratio <= GOAL else "MISSES"
    print(f"OVERHEAD RATIO  egbench(settle+observe+execute) / bare(same steps + renders) = {ratio:.2f}")
    print(f"                goal ≤ {GOAL:.2f}: {verdict} the goal")
    print(
        f"                without the per-object model rebuild + the camera's binding "
        f"({len(rebuilt)}/{n} trials): {ratio_steady:.2f}"
    )
    cloud_work = probe["observe_points"] - probe["renderer_create"] - probe["render"] + probe["normals"] + probe["fps"]
    print(
        f"                and also without the point-cloud work (mask, normals, FPS): "
        f"{(sim_egb - one_off - cloud_work) / sim_bare:.2f}"
    )
    print()
    print("where the extra time goes (mean ms per trial)")
    settle_other = egb["settle"] - probe["load_object"] - bar["settle"]
    obs_post = probe["observe_points"] - probe["renderer_create"] - probe["render"]
    fps_ran = sum(1 for r in rows if r["probes"].points_seen > settings.cloud_points)
    obs_other = egb["observe"] - probe["observe_points"] - probe["normals"] - probe["fps"]
    lines = [
        ("settle: load_object, object changed (recompile)", sum(r["probes"].s["load_object"] for r in rebuilt)),
        (
            "settle: load_object, same object (reset + park)",
            probe["load_object"] - sum(r["probes"].s["load_object"] for r in rebuilt),
        ),
        ("settle: place, pose, speed checks (rest)", settle_other),
        ("observe: the camera bound to a new model", probe["renderer_create"]),
        ("observe: the render, egbench minus bare", probe["render"] - bar["observe"]),
        ("observe: mask + back-projection", obs_post),
        ("observe: estimate_normals (k-d tree + PCA)", probe["normals"]),
        (f"observe: farthest_point_sampling (ran {fps_ran}/{n})", probe["fps"]),
        ("observe: subsample and rest", obs_other),
        ("execute: in mj_step, egbench minus bare", probe["mj_step_execute"] - bar["execute"]),
        ("execute: Python between the steps", egb["execute"] - probe["mj_step_execute"]),
    ]
    for label, seconds in lines:
        print(f"  {label:<48}{ms(seconds / n)}")
    if exec_calls:
        python = (egb["execute"] - probe["mj_step_execute"]) / exec_calls * 1e6
        print(
            f"  execute: {exec_calls / max(executed, 1):.0f} mj_step calls per executed trial "
            f"({executed}/{n} trials reached execute); per call bare {bar['execute'] / exec_calls * 1e6:.0f} µs "
            f"(its own loop included), egbench {probe['mj_step_execute'] / exec_calls * 1e6:.0f} µs in mj_step "
            f"+ {python:.0f} µs of Python around it"
        )
    print()
    assert scene is not None
    interleaved = interleaved_step_us(scene)
    tick = tick_costs(scene, settings)
    dt = settings.control_dt
    exec_steps = sum(r["bare"]["execute_steps"] for r in rows) / max(executed, 1)
    frames = round(exec_steps * scene.clock.timestep / settings.record_dt)
    slerp_ticks = round(settings.approach_s / dt) + round(settings.lift_s / dt)
    close_ticks = round(settings.close_s / dt)
    print("what the Python between the steps is made of, per call in isolation (µs)")
    print(f"  {'interpolate_pose (batched Slerp, per pose)':<52}{tick['interpolate_pose']:9.1f}")
    print(f"  {'scene.command (matmul + mju_mat2Quat)':<52}{tick['command']:9.1f}")
    print(f"  {'fingers_touching (the close phase, every tick)':<52}{tick['touching']:9.1f}")
    print(f"  {'trace.maybe_record, record off':<52}{tick['record_off']:9.1f}")
    print(f"  {'trace.maybe_record, record on (per frame)':<52}{tick['record_on']:9.1f}")
    print(f"  {'_ramp tick, wrist moving (path + mocap per step)':<52}{tick['drive_slerp']:9.1f}")
    print(f"  {'_ramp tick, fixed segment':<52}{tick['drive_fixed']:9.1f}")
    estimate = slerp_ticks * tick["drive_slerp"] + close_ticks * (tick["command"] + tick["touching"])
    measured = (egb["execute"] - probe["mj_step_execute"]) / max(executed, 1)
    print(
        f"  → {slerp_ticks} approach/lift ticks + ~{close_ticks} close ticks ≈ {estimate / 1e3:.1f} ms per executed "
        f"trial; measured {measured * 1e3:.1f} ms"
    )
    print(
        "  mj_step of this scene, µs inside one call (best of 3 × 2000): "
        + ", ".join(f"{name} {us:.1f}" for name, us in interleaved.items())
    )
    print(
        f"  → with recording on (the CLI default) add ~{frames} frames x {tick['record_on']:.0f} µs "
        f"≈ {frames * tick['record_on'] / 1e3:.1f} ms per executed trial"
    )
    print()
    err = max(r["bare"]["replay_qpos_err"] for r in rows)
    pix = [(r["probes"].points_seen, r["bare"]["object_pixels"]) for r in rows]
    print(
        f"checks: bare replay reproduces the trajectory (max |Δqpos| at the end {err:.1e}); "
        f"object pixels egbench/bare {pix}; "
        + (
            "capture pass reproduced every timed trial, execute steps = details['sim_steps']"
            if not mismatches
            else f"capture DIFFERED for {mismatches}"
        )
    )
    bare.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
