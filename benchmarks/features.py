"""The paper's Table I, measured here: EfficientGrasp's gripper feature against UniGrasp's, in one run.

    python benchmarks/features.py --data DIR [--grippers ...] [--steps 3] [--config small]

Per gripper and method: the feature's input (clouds × points), extraction time (the input built from the gripper
folder with no cache — the workspace by forward kinematics of 4096 actuator samples, or the link clouds posed at
the operation modes — then encoded) and peak memory during it. Per method: peak memory during one training step of
the gripper autoencoder and of PSSN stage 1 (batch 8), training time per epoch of each phase (extrapolated from
``--steps`` timed steps on the dataset's training views, the schedule of ``egbench train pssn``), and the PSSN's
size on disk for the small and the paper configs (the saved weights without the decoder, as shipped). Then the
ratios EfficientGrasp/UniGrasp beside the paper's.

Each measurement runs in a fresh child process (one torch thread), so its peak resident memory is its own: "peak
memory" is the growth of the peak RSS over the RSS just before the measured step. Times are the process's CPU
time (``time.process_time``: one thread, so the compute itself, not what other jobs on a shared machine took).
Run on demand, never in CI.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import dataclasses
import json
import math
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

METHODS = ("efficientgrasp", "unigrasp", "unigrasp-insufficient")
LABEL = {"efficientgrasp": "EfficientGrasp", "unigrasp": "UniGrasp", "unigrasp-insufficient": "UniGrasp (I)"}
GRIPPERS = ("barrett_bh8_280", "four_finger", "kinova_kg3", "parallel_jaw", "robotiq_3f", "ruth")
# The paper's Table I (EfficientGrasp vs UniGrasp): feature extraction time, training memory, PSSN size.
PAPER = {"extract_s": (1.67, 2.04), "train_mb": (873, 4777), "pssn_mb": (282, 317)}


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return math.nan


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def net(method: str, config: str):
    from egbench_efficientgrasp.networks import NetConfig

    return dataclasses.replace(NetConfig.named(config), feature=method)


# --- children ------------------------------------------------------------------------------------------------------


def child_extract(method: str, gripper_name: str, config: str) -> dict:
    import scipy.spatial  # noqa: F401 — imports are not extraction
    import torch
    import trimesh  # noqa: F401

    import egbench.hands.workspace  # noqa: F401
    import egbench_unigrasp.feature  # noqa: F401
    from egbench.errors import UnsupportedGripperError
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_efficientgrasp.networks import PSSN

    torch.manual_seed(0)
    model = PSSN(net(method, config)).eval()
    gripper = gripper_by_name_or_folder(gripper_name)
    before = rss_mb()
    start = time.process_time()
    try:
        with torch.no_grad():
            inputs = model.autoencoder.gripper_input(gripper)
            built = time.process_time()
            feature = model.autoencoder.feature(inputs)
    except UnsupportedGripperError as exc:
        return {"unsupported": str(exc)}
    end = time.process_time()
    shape = tuple(inputs[0].shape)
    if method == "efficientgrasp":
        size = {"clouds": 1, "points": shape[0], "point_dims": 3 * gripper.n_fingers}
    else:
        size = {"clouds": shape[0], "points": shape[1], "point_dims": 3}
    return {
        **size,
        "input_s": built - start,
        "encode_s": end - built,
        "extract_s": end - start,
        "peak_mb": max(0.0, peak_mb() - before),
        "feature_dim": int(feature.shape[0]),
    }


def child_train(method: str, data: Path, config: str, steps: int, what: str) -> dict:
    import numpy as np
    import torch

    from egbench.errors import UnsupportedGripperError
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_efficientgrasp.data import dataset_grippers, load_samples
    from egbench_efficientgrasp.networks import PSSN
    from egbench_efficientgrasp.training import TrainConfig, Views, stage_step

    train_config = TrainConfig(config=config, feature=method)
    torch.manual_seed(0)
    model = PSSN(train_config.net())
    inputs = {}
    for name in sorted(dataset_grippers(data)):
        try:
            inputs[name] = model.autoencoder.gripper_input(gripper_by_name_or_folder(name))
        except UnsupportedGripperError:
            continue
    rng = np.random.default_rng(0)
    if what == "ae":
        optimiser = torch.optim.Adam(model.autoencoder.parameters(), lr=train_config.ae_lr)
        model.autoencoder.train()
        batch = [inputs[n] for n in sorted(inputs)]
        before = rss_mb()
        times = []
        for _ in range(steps + 1):
            start = time.process_time()
            loss = model.autoencoder.ae_loss(batch, rng, train_config.ae_rows, train_config.ae_clouds)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            times.append(time.process_time() - start)
        step_s = float(np.median(times[1:]))
        return {"peak_mb": max(0.0, peak_mb() - before), "epoch_s": {"ae": step_s * train_config.ae_steps_per_epoch}}
    samples = load_samples(data, ("train",), exclude=[n for n in dataset_grippers(data) if n not in inputs])
    model.eval()
    with torch.no_grad():
        features = {n: model.autoencoder.feature(x) for n, x in inputs.items()}
    views = Views(samples, model, "cpu")
    out: dict = {"epoch_s": {}, "views": len(samples)}
    B = train_config.batch_size
    for stage in (1, 2, 3):
        indices = [i for i, s in enumerate(samples) if len(s.truth) >= stage]
        chunks = [indices[b : b + B] for b in range(0, len(indices), B)][: steps + 1]
        params = [p for m in model.stage_modules(stage) for p in m.parameters()]
        optimiser = torch.optim.Adam(params, lr=train_config.lr)
        cache = None
        if stage > 1:
            needed = sorted({i for c in chunks for i in c})
            cache = {"h": {}, "logits": {}, "g": features}
            with torch.no_grad():
                for i in needed:
                    xyz, normals, plan = views.batch([i])
                    h, logits = model.features(xyz, normals, features[samples[i].gripper][None], plan)
                    cache["h"][i], cache["logits"][i] = h[0], logits[0]
        for module in model.stage_modules(stage):
            module.train()
        before = rss_mb()
        times = []
        for chunk in chunks:
            start = time.process_time()
            stage_step(model, views, features, cache, chunk, stage, rng, optimiser, rng)
            times.append(time.process_time() - start)
        if stage == 1:
            out["peak_mb"] = max(0.0, peak_mb() - before)
        timed = times[1:] or times
        out["epoch_s"][f"stage{stage}"] = float(np.median(timed)) * math.ceil(len(indices) / B)
    return out


def child_size(method: str) -> dict:
    import torch

    from egbench_efficientgrasp.networks import PSSN
    from egbench_efficientgrasp.training import model_payload

    out = {}
    for config in ("small", "paper"):
        model = PSSN(net(method, config))
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "model.pt"
            torch.save(model_payload(model, {}), path)
            out[config] = {
                "mb": path.stat().st_size / 1e6,
                "params": sum(p.numel() for k, p in model.state_dict().items() if not k.startswith("autoencoder.dec")),
                "encoder_params": sum(
                    p.numel() for k, p in model.state_dict().items() if k.startswith("autoencoder.enc")
                ),
            }
    return out


def child(args: argparse.Namespace) -> None:
    import torch

    torch.set_num_threads(1)
    job = json.loads(args.child)
    if job["kind"] == "extract":
        result = child_extract(job["method"], job["gripper"], job["config"])
    elif job["kind"] == "size":
        result = child_size(job["method"])
    else:
        result = child_train(job["method"], Path(job["data"]), job["config"], job["steps"], job["kind"])
    print(json.dumps(result))


# --- the parent ----------------------------------------------------------------------------------------------------


def run_child(job: dict) -> dict:
    with tempfile.TemporaryDirectory() as cache:  # no cached workspace: extraction from the folder
        env = {**os.environ, "EGBENCH_CACHE": cache, "OMP_NUM_THREADS": "1"}
        out = subprocess.run(
            [sys.executable, __file__, "--child", json.dumps(job)], capture_output=True, text=True, env=env
        )
    if out.returncode != 0:
        raise SystemExit(f"benchmark child {job} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def fmt(value: float, digits: int = 2) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def ratio(a, b) -> str:
    return "–" if not a or not b else f"{a / b:.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, help="dataset (egbench data generate) for the training-step rows")
    parser.add_argument("--grippers", nargs="*", default=list(GRIPPERS))
    parser.add_argument("--methods", nargs="*", default=list(METHODS), choices=METHODS)
    parser.add_argument("--steps", type=int, default=3, help="timed training steps per phase (after one warm-up)")
    parser.add_argument("--config", default="small", help="network config for extraction and training steps")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    extract = {
        (m, g): run_child({"kind": "extract", "method": m, "gripper": g, "config": args.config})
        for m in args.methods
        for g in args.grippers
    }
    train = {}
    if args.data:
        for m in args.methods:
            job = {"method": m, "data": str(args.data), "config": args.config, "steps": args.steps}
            ae, stages = run_child({**job, "kind": "ae"}), run_child({**job, "kind": "stages"})
            train[m] = {"ae_mb": ae["peak_mb"], "stage1_mb": stages["peak_mb"], **ae["epoch_s"], **stages["epoch_s"]}
    sizes = {m: run_child({"kind": "size", "method": m}) for m in args.methods}

    print(f"## Feature extraction per gripper (config {args.config}, one torch thread, no cache)\n")
    print("| gripper | method | input (clouds × points × dims) | build (CPU s) | encode | total | peak (MB) |")
    print("|---|---|---|---|---|---|---|")
    for g in args.grippers:
        for m in args.methods:
            r = extract[(m, g)]
            if "unsupported" in r:
                print(f"| {g} | {LABEL[m]} | unsupported (closed loops): failed (0) | – | – | – | – |")
                continue
            size = f"{r['clouds']} × {r['points']} × {r['point_dims']}"
            cells = (
                f"{fmt(r['input_s'], 3)} | {fmt(r['encode_s'], 3)} | {fmt(r['extract_s'], 3)} | {fmt(r['peak_mb'], 0)}"
            )
            print(f"| {g} | {LABEL[m]} | {size} | {cells} |")

    if train:
        print("\n## Training (per method, the dataset's training views)\n")
        print("| method | peak MB, AE step | peak MB, stage-1 step (batch 8) | CPU s/epoch: AE | stage 1 | 2 | 3 |")
        print("|---|---|---|---|---|---|---|")
        for m, t in train.items():
            cells = " | ".join(fmt(t.get(k), 1) for k in ("ae", "stage1", "stage2", "stage3"))
            print(f"| {LABEL[m]} | {fmt(t['ae_mb'], 0)} | {fmt(t['stage1_mb'], 0)} | {cells} |")

    print("\n## PSSN size on disk (weights without the decoder, as shipped)\n")
    print("| method | small (MB) | params | gripper encoder params | paper config (MB) | params |")
    print("|---|---|---|---|---|---|")
    for m, s in sizes.items():
        small, paper = s["small"], s["paper"]
        print(
            f"| {LABEL[m]} | {small['mb']:.2f} | {small['params']:,} | {small['encoder_params']:,} | "
            f"{paper['mb']:.1f} | {paper['params']:,} |"
        )

    if "efficientgrasp" in args.methods and "unigrasp" in args.methods:
        print("\n## EfficientGrasp / UniGrasp, beside the paper's\n")
        print("| quantity | here: E | here: U | E/U here | paper E | paper U | E/U paper |")
        print("|---|---|---|---|---|---|---|")
        both = [g for g in args.grippers if "unsupported" not in extract[("unigrasp", g)]]
        e = sum(extract[("efficientgrasp", g)]["extract_s"] for g in both) / max(1, len(both))
        u = sum(extract[("unigrasp", g)]["extract_s"] for g in both) / max(1, len(both))
        pe, pu = PAPER["extract_s"]
        print(f"| feature extraction (CPU s, mean over {len(both)} grippers) | {e:.3f} | {u:.3f} | {ratio(e, u)} | "
              f"{pe} | {pu} | {pe / pu:.2f} |")  # fmt: skip
        em = sum(extract[("efficientgrasp", g)]["peak_mb"] for g in both) / max(1, len(both))
        um = sum(extract[("unigrasp", g)]["peak_mb"] for g in both) / max(1, len(both))
        print(f"| extraction peak memory (MB, mean) | {em:.0f} | {um:.0f} | {ratio(em, um)} | – | – | – |")
        pe, pu = PAPER["train_mb"]
        if train:
            for key, what in (("ae_mb", "AE step"), ("stage1_mb", "stage-1 step")):
                a, b = train["efficientgrasp"][key], train["unigrasp"][key]
                cut = f" ({100 * (1 - a / b):.1f} % less)" if b else ""
                print(f"| training memory, {what} (MB) | {a:.0f} | {b:.0f} | {ratio(a, b)}{cut} | {pe} | {pu} | "
                      f"{pe / pu:.2f} (81.7 % less) |")  # fmt: skip
        pe, pu = PAPER["pssn_mb"]
        for config in ("small", "paper"):
            a, b = sizes["efficientgrasp"][config]["mb"], sizes["unigrasp"][config]["mb"]
            print(f"| PSSN on disk, {config} config (MB) | {a:.2f} | {b:.2f} | {ratio(a, b)} | {pe} | {pu} | "
                  f"{pe / pu:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
