"""Summaries of a dataset directory: per gripper and object, per stage, the reachable share, score histograms and
the force-closure share across friction coefficients."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from egbench.dataset.shards import read_index, read_manifest, read_shard


@dataclasses.dataclass
class GripperStats:
    gripper: str
    views: int = 0
    objects: set[str] = dataclasses.field(default_factory=set)
    per_split: dict[str, int] = dataclasses.field(default_factory=dict)
    counts: dict[str, int] = dataclasses.field(default_factory=dict)
    stage_labels: dict[str, int] = dataclasses.field(default_factory=dict)  # points / pairs / triples with a positive
    positive_gqs: list[np.ndarray] = dataclasses.field(default_factory=list)
    positive_epsilon: list[np.ndarray] = dataclasses.field(default_factory=list)
    audit_gqs: list[np.ndarray] = dataclasses.field(default_factory=list)
    audit_epsilon: list[np.ndarray] = dataclasses.field(default_factory=list)
    audit_sweep: list[np.ndarray] = dataclasses.field(default_factory=list)
    per_object: dict[str, int] = dataclasses.field(default_factory=dict)  # positives per object

    def share(self, key: str, of: str) -> float:
        return self.counts.get(key, 0) / max(1, self.counts.get(of, 0))


@dataclasses.dataclass
class DatasetStats:
    directory: Path
    manifest: dict[str, Any]
    grippers: dict[str, GripperStats]

    @property
    def mus(self) -> list[float]:
        return list(self.manifest["spec"]["labels"]["mu_sweep"])

    def mu_sweep(self) -> dict[str, list[float]]:
        """Per gripper, the share of uniformly sampled candidates in force closure (ε > 0) at each μ."""
        out = {}
        for name, g in self.grippers.items():
            sweep = np.concatenate(g.audit_sweep) if g.audit_sweep else np.zeros((0, len(self.mus)))
            out[name] = [float(np.mean(sweep[:, i] > 0)) if len(sweep) else 0.0 for i in range(len(self.mus))]
        return out


def dataset_stats(directory: Path) -> DatasetStats:
    directory = Path(directory)
    manifest = read_manifest(directory)
    grippers: dict[str, GripperStats] = {}
    for entry in read_index(directory):
        g = grippers.setdefault(entry["gripper"], GripperStats(entry["gripper"]))
        arrays, _ = read_shard(directory / entry["shard"])
        g.views += 1
        obj = f"{entry['object_set']}/{entry['object_name']}"
        g.objects.add(obj)
        g.per_split[entry["split"]] = g.per_split.get(entry["split"], 0) + 1
        for key, value in entry["counts"].items():
            g.counts[key] = g.counts.get(key, 0) + int(value)
        g.per_object[obj] = g.per_object.get(obj, 0) + int(entry["counts"].get("positives", 0))
        for stage, key in (("points", "point_count"), ("pairs", "pair_count"), ("triples", "triple_count")):
            if key in arrays:
                g.stage_labels[stage] = g.stage_labels.get(stage, 0) + int(np.count_nonzero(arrays[key]))
        if "checked_positive" in arrays:
            positive = arrays["checked_positive"]
            g.positive_gqs.append(arrays["checked_gqs"][positive])
            g.positive_epsilon.append(arrays["checked_epsilon"][positive])
            g.audit_gqs.append(arrays["audit_gqs"])
            g.audit_epsilon.append(arrays["audit_epsilon"])
            g.audit_sweep.append(arrays["audit_epsilon_sweep"])
    return DatasetStats(directory, manifest, grippers)


def render_stats(stats: DatasetStats) -> list[Any]:
    from rich.table import Table

    overview = Table(title=f"dataset {stats.manifest['spec']['name']} ({stats.directory})")
    for col in (
        "gripper",
        "views",
        "objects",
        "views per split",
        "candidates",
        "GQS > thr",
        "checked",
        "ε > 0",
        "reachable",
        "positives",
        "points / pairs / triples",
        "reachable (audit)",
        "positive (audit)",
    ):
        overview.add_column(col)
    for name, g in sorted(stats.grippers.items()):
        c = g.counts
        stages = " / ".join(str(g.stage_labels.get(s, "-")) for s in ("points", "pairs", "triples"))
        overview.add_row(
            name,
            str(g.views),
            str(len(g.objects)),
            ", ".join(f"{k} {v}" for k, v in sorted(g.per_split.items())),
            str(c.get("candidates", 0)),
            str(c.get("gqs_pass", 0)),
            str(c.get("checked", 0)),
            str(c.get("epsilon_pass", 0)),
            str(c.get("reachable", 0)),
            str(c.get("positives", 0)),
            stages,
            f"{g.share('audit_reachable', 'audit'):.1%}",
            f"{g.share('audit_positives', 'audit'):.2%}",
        )
    sweep = Table(title="share of sampled candidates in force closure (ε > 0) by friction coefficient μ")
    sweep.add_column("gripper")
    for mu in stats.mus:
        sweep.add_column(f"μ={mu:g}")
    for name, shares in sorted(stats.mu_sweep().items()):
        sweep.add_row(name, *(f"{s:.1%}" for s in shares))
    objects = Table(title="positives per object (all grippers)")
    objects.add_column("object")
    for name in sorted(stats.grippers):
        objects.add_column(name)
    names = sorted({o for g in stats.grippers.values() for o in g.objects})
    for obj in names:
        objects.add_row(obj, *(str(stats.grippers[g].per_object.get(obj, "-")) for g in sorted(stats.grippers)))
    return [overview, sweep, objects]


def write_plots(stats: DatasetStats, out_dir: Path) -> list[Path]:
    """gqs.png and epsilon.png (histograms per gripper, sampled candidates and positives) and mu_sweep.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    mu = stats.manifest["spec"]["labels"]["mu"]
    for score, title in (("gqs", "GQS"), ("epsilon", f"ε-quality (μ = {mu:g})")):
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
        for name, g in sorted(stats.grippers.items()):
            for ax, values in zip(axes, (getattr(g, f"audit_{score}"), getattr(g, f"positive_{score}")), strict=True):
                v = np.concatenate(values) if values else np.zeros(0)
                v = v[np.isfinite(v)]  # ε is NaN where qhull failed: unknown, not plotted
                if len(v):
                    ax.hist(v, bins=40, histtype="step", label=f"{name} ({len(v)})")
        axes[0].set_title(f"{title}: sampled candidates")
        axes[1].set_title(f"{title}: positives")
        for ax in axes:
            ax.set_xlabel(title)
            ax.set_ylabel("sets")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = out_dir / f"{score}.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, shares in sorted(stats.mu_sweep().items()):
        ax.plot(stats.mus, shares, marker="o", label=name)
    ax.set_xlabel("friction coefficient μ")
    ax.set_ylabel("share of sampled sets with ε > 0")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = out_dir / "mu_sweep.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return [*paths, path]
