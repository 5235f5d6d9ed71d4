"""Table II of the paper: Top-1 and Top-10 accuracy within 5 mm, per stage and per gripper, on a dataset split.

A view counts for a stage when it has ground truth at that stage (a positive set; triples only for N ≥ 3). The
network runs as at inference (no teacher forcing): the stage's k-th best set is right when every member lies
within 5 mm of a distinct member of one ground-truth set of that stage. ``chance`` is the Top-1 of a uniformly
random point for stage 1 (the share of points within 5 mm of a positive point), for scale. A gripper the model's
gripper encoder cannot represent (UniGrasp: closed loops) gets a row marked ``unsupported``: "failed (0)".
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from egbench_efficientgrasp.data import gripper_folders, load_samples

STAGES = (1, 2, 3)


@dataclasses.dataclass
class Row:
    gripper: str
    n_fingers: int
    views: dict[int, int]  # stage → views with ground truth
    top1: dict[int, float]
    top10: dict[int, float]
    chance1: float
    unsupported: bool = False
    ceiling: dict[int, float] = dataclasses.field(default_factory=dict)  # stage 2/3: candidates held a right set


def evaluate(
    model_path: Path,
    data: Path,
    split: str = "test",
    grippers: list[str] | None = None,
    device: str = "cpu",
    modes: str | None = None,
    k: tuple[int, int, int] | None = None,
    spannable: bool = False,
) -> list[Row]:
    """Table II rows. ``modes`` (a UniGrasp model only): ``insufficient`` gives the network the feature of three
    operation modes instead of the ones it was trained with (the *I* row without a model of its own). ``k``:
    k₁, k₂, k₃ at inference (default: the model's). ``spannable``: sets whose contacts are closer than the dataset's
    ``min_separation`` or farther apart than the gripper's fingertips reach are never proposed (the labeller's own
    candidate rule, so no such set is ever a positive)."""
    import torch

    from egbench.errors import UnsupportedGripperError
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_efficientgrasp.networks import near_truth
    from egbench_efficientgrasp.training import Views, group_by_fingers, load_model, pad_truth, stage_hits

    model, _ = load_model(model_path, device)
    if modes is not None:
        if not hasattr(model.autoencoder, "subset"):
            from egbench.errors import ConfigError

            raise ConfigError(f"{model_path}: --modes is for a UniGrasp model (this one is {model.config.feature})")
        model.autoencoder.subset = modes
    samples = load_samples(data, (split,), grippers=grippers)
    folders = gripper_folders(data)  # a gripper the spec gave by path (a generated one) is opened from there
    features, unsupported = {}, {}
    with torch.no_grad():
        for name in sorted({s.gripper for s in samples}):
            gripper = gripper_by_name_or_folder(folders.get(name, name))
            try:
                features[name] = model.feature_of(gripper)
            except UnsupportedGripperError:
                unsupported[name] = gripper.n_fingers
    samples = [s for s in samples if s.gripper in features]
    rows = [Row(n, f, {}, {}, {}, float("nan"), unsupported=True) for n, f in unsupported.items()]
    if not samples:
        return rows
    views = Views(samples, model, device)
    names = sorted(features)
    ceilings: dict = {}
    spans = None
    if spannable:
        from egbench.grasp.candidates import gripper_span

        separation = dataset_min_separation(data)
        spans = {n: (separation, gripper_span(gripper_by_name_or_folder(folders.get(n, n)))) for n in names}
    hits = stage_hits(model, views, features, group_by_fingers(samples), 8, ceilings=ceilings, k=k, spans=spans)
    for name in names:
        mine = [i for i, s in enumerate(samples) if s.gripper == name]
        chance = []
        for i in mine:
            truth, _ = pad_truth([samples[i].truth[0]], 1, device)
            chance.append(float(near_truth(views.xyz[i][None].to(device), truth).flatten(2).any(-1).float().mean()))
        row = Row(name, samples[mine[0]].n_fingers, {}, {}, {}, float(np.mean(chance)))
        for stage in STAGES:
            scored = [hits[i][stage] for i in mine if stage in hits.get(i, {})]
            if scored:
                row.views[stage] = len(scored)
                row.top1[stage] = float(np.mean([a for a, _ in scored]))
                row.top10[stage] = float(np.mean([b for _, b in scored]))
            held = [ceilings[i][stage] for i in mine if stage in ceilings.get(i, {})]
            if held:
                row.ceiling[stage] = float(np.mean(held))
        rows.append(row)
    return sorted(rows, key=lambda r: r.gripper)


def dataset_min_separation(data: Path) -> float:
    """The smallest distance between two contacts the dataset's labeller allowed (its spec, else the default)."""
    from egbench.dataset.shards import read_manifest
    from egbench.dataset.spec import LabelSettings

    labels = (read_manifest(Path(data)).get("spec") or {}).get("labels") or {}
    return float(labels.get("min_separation", LabelSettings.model_fields["min_separation"].default))


def match_points(proposed: np.ndarray, truth: np.ndarray, radius: float = 0.005) -> np.ndarray:
    """(K, s, 3) proposed sets against (G, s, 3) ground-truth sets by position: every member within ``radius`` of a
    distinct member of one set, under any assignment → (K,) bool."""
    import itertools

    if len(truth) == 0:
        return np.zeros(len(proposed), bool)
    s = proposed.shape[1]
    d = np.linalg.norm(proposed[:, None, :, None, :] - truth[None, :, None, :, :], axis=-1) <= radius  # K,G,s,s
    out = np.zeros(d.shape[:2], bool)
    for perm in itertools.permutations(range(s)):
        out |= np.all(d[:, :, np.arange(s), list(perm)], axis=-1)
    return out.any(axis=1)


def evaluate_observed(
    model_path: Path, data: Path, split: str = "test", complete: str = "none", grippers: list[str] | None = None
) -> list[Row]:
    """Table II from what a trial gives the generator: the observed cloud (optionally mirror-completed) in, the
    proposed sets matched by position (5 mm) against the positives labelled on the whole surface."""
    from egbench.dataset.shards import read_index, read_shard
    from egbench.errors import UnsupportedGripperError
    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.interfaces import ObjectCloud
    from egbench_efficientgrasp.generator import EfficientGraspConfig, EfficientGraspContactGenerator

    generator = EfficientGraspContactGenerator(
        EfficientGraspConfig(checkpoint=str(model_path), complete=complete)  # type: ignore[arg-type]
    )
    hits: dict[str, dict[int, list[tuple[bool, bool]]]] = {}
    fingers: dict[str, int] = {}
    folders = gripper_folders(data)
    unsupported: set[str] = set()
    for entry in read_index(Path(data)):
        if entry["split"] != split or (grippers and entry["gripper"] not in grippers):
            continue
        if entry.get("counts", {}).get("positives", 0) == 0:
            continue
        arrays, _ = read_shard(Path(data) / entry["shard"])
        if "label_points" not in arrays:
            continue
        gripper = gripper_by_name_or_folder(folders.get(entry["gripper"], entry["gripper"]))
        fingers[gripper.name] = gripper.n_fingers
        cloud = generator.input_cloud(ObjectCloud(arrays["points"].astype(float), arrays["normals"].astype(float)))
        try:
            proposal = generator.scores(cloud, gripper)
        except UnsupportedGripperError:
            unsupported.add(gripper.name)
            continue
        label = arrays["label_points"].astype(float)
        truths = [np.flatnonzero(arrays["point_count"] > 0)[:, None], arrays["pairs"].reshape(-1, 2)]
        if gripper.n_fingers >= 3:
            truths.append(arrays["triples"].reshape(-1, 3))
        for stage in range(1, min(gripper.n_fingers, 3) + 1):
            sets = proposal.sets[stage - 1][0, :10].cpu().numpy()
            hit = match_points(cloud.points[sets], label[truths[stage - 1]])
            hits.setdefault(gripper.name, {}).setdefault(stage, []).append((bool(hit[0]), bool(hit.any())))
    rows = [Row(n, fingers[n], {}, {}, {}, float("nan"), unsupported=True) for n in sorted(unsupported)]
    for name in sorted(hits):
        row = Row(name, fingers[name], {}, {}, {}, float("nan"))
        for stage, scored in hits[name].items():
            row.views[stage] = len(scored)
            row.top1[stage] = float(np.mean([a for a, _ in scored]))
            row.top10[stage] = float(np.mean([b for _, b in scored]))
        rows.append(row)
    return sorted(rows, key=lambda r: r.gripper)


def _cell(row: Row, stage: int, which: str) -> str:
    if row.unsupported:
        return "failed (0)" if stage <= min(row.n_fingers, 3) else "–"
    values = row.top1 if which == "top1" else row.top10
    return f"{100 * values[stage]:.1f}" if stage in values else "–"


def _ceiling(row: Row) -> str:
    return " / ".join(f"{100 * row.ceiling[s]:.1f}" if s in row.ceiling else "–" for s in (2, 3))


def to_markdown(rows: list[Row]) -> str:
    lines = [
        "| gripper | views (1/2/3) | stage 1 Top1 | Top10 | stage 2 Top1 | Top10 | stage 3 Top1 | Top10 "
        "| chance (stage 1 Top1) | right set among candidates (stage 2 / 3) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        views = "/".join(str(r.views.get(s, "–")) for s in STAGES)
        cells = " | ".join(f"{_cell(r, s, 'top1')} | {_cell(r, s, 'top10')}" for s in STAGES)
        chance = "–" if np.isnan(r.chance1) else f"{100 * r.chance1:.1f}"
        lines.append(f"| {r.gripper} | {views} | {cells} | {chance} | {_ceiling(r)} |")
    return "\n".join(lines)


def render(rows: list[Row]):
    from rich.table import Table

    table = Table(title="PSSN accuracy (%), Top-k within 5 mm (paper Table II)")
    for col in (
        "gripper",
        "views 1/2/3",
        "S1 Top1",
        "S1 Top10",
        "S2 Top1",
        "S2 Top10",
        "S3 Top1",
        "S3 Top10",
        "chance",
        "held S2/S3",
    ):
        table.add_column(col, justify="left" if col == "gripper" else "right")
    for r in rows:
        views = "/".join(str(r.views.get(s, "–")) for s in STAGES)
        cells = [c for s in STAGES for c in (_cell(r, s, "top1"), _cell(r, s, "top10"))]
        chance = "–" if np.isnan(r.chance1) else f"{100 * r.chance1:.1f}"
        table.add_row(r.gripper, views, *cells, chance, _ceiling(r))
    return table
