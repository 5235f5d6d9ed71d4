"""The PNG plots of ``egbench report`` (matplotlib with the headless Agg backend, imported inside ``write_plots``,
never at ``import egbench``): success with binomial intervals, GQS of executed sets, failure reasons, IK error and
PSSN accuracy per epoch."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from egbench.errors import StoreError

if TYPE_CHECKING:
    from egbench.results.paper import Cell

DPI = 80  # small files: the report is committed as documentation
BACKEND_ORDER = ("pybullet", "mujoco", "sapien")
IK_ORDER = ("sac", "analytic")
# Failure reasons: no green (success is green), in a fixed order of the sorted reasons.
FAILURE_COLOURS = (
    "tab:red",
    "tab:orange",
    "tab:blue",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
    "black",
)


def read_progress(path: Path) -> list[dict[str, Any]]:
    """The rows of a PSSN training log (``egbench train pssn``'s progress.csv: phase, epoch, test_top1, test_top10)."""
    try:
        with Path(path).open(newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as exc:
        raise StoreError(f"{path}: cannot read the training log ({exc.strerror})") from exc
    need = {"phase", "epoch", "test_top1", "test_top10"}
    if not rows or not need <= set(rows[0]):
        raise StoreError(f"{path}: not a PSSN progress CSV (needs the columns {', '.join(sorted(need))})")
    return rows


def _ordered(values: set[str], order: tuple[str, ...]) -> list[str]:
    return sorted(values, key=lambda v: (order.index(v) if v in order else len(order), v))


def _methods(cells: list[Cell]) -> list[str]:
    from egbench.results.paper import METHOD_ORDER

    labels = {_method(c) for c in cells}
    return sorted(
        labels,
        key=lambda m: (
            METHOD_ORDER.index(m.split("@")[0]) if m.split("@")[0] in METHOD_ORDER else len(METHOD_ORDER),
            m,
        ),
    )


def _method(c: Cell) -> str:
    return c.label or c.generator


def write_plots(cells: list[Cell], out: Path, progress: list[tuple[str, list[dict[str, Any]]]]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    written = [
        _success(plt, cells, out / "success.png"),
        _gqs(plt, cells, out / "gqs.png"),
        _failures(plt, cells, out / "failures.png"),
        _ik_error(plt, cells, out / "ik_error.png"),
    ]
    if progress:
        written.append(_pssn(plt, progress, out / "pssn_accuracy.png"))
    return written


def _grid(plt, rows: int, cols: int, width: float, height: float):
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False)
    return fig, axes


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _success(plt, cells: list[Cell], path: Path) -> Path:
    """Success rate per gripper × method, one panel per backend (columns) and IK solver (rows), with the 95 % Wilson
    interval and the paper's number (its PyBullet + SAC setup) as a black mark."""
    from egbench.results.paper import PAPER_TABLE3

    sims = _ordered({c.simulator for c in cells}, BACKEND_ORDER)
    iks = _ordered({c.ik_solver for c in cells}, IK_ORDER)
    grippers = sorted({f"{c.gripper}/{c.arm}" for c in cells})
    methods = _methods(cells)
    fig, axes = _grid(plt, len(iks), len(sims), max(3.2, 1.3 * len(grippers) + 1), 2.8)
    width = 0.8 / max(1, len(methods))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, ik in enumerate(iks):
        for j, sim in enumerate(sims):
            ax = axes[i][j]
            for m, method in enumerate(methods):
                for g, gripper in enumerate(grippers):
                    chosen = [
                        c
                        for c in cells
                        if (c.simulator, c.ik_solver, f"{c.gripper}/{c.arm}", _method(c)) == (sim, ik, gripper, method)
                    ]
                    if not chosen or not chosen[0].summary.trials:
                        continue
                    c = chosen[0]
                    x = g + (m - (len(methods) - 1) / 2) * width
                    rate = c.summary.success_rate
                    low, high = c.ci
                    ax.bar(x, 100 * rate, width, color=colours[m % len(colours)], label=method if g == 0 else None)
                    ax.errorbar(
                        x, 100 * rate, yerr=[[100 * (rate - low)], [100 * (high - rate)]], color="k", capsize=2, lw=0.8
                    )
                    if c.unsupported:
                        ax.text(x, 2, "×", ha="center", fontsize=9)
                    paper = PAPER_TABLE3.get((c.gripper, c.generator))
                    if paper is not None:
                        ax.plot(x, paper[0], "k_", ms=10, mew=2)
            ax.set_xticks(range(len(grippers)), [g.replace("/", "\n") for g in grippers], fontsize=7)
            ax.set_ylim(0, 105)
            ax.set_title(f"{sim} · IK {ik}", fontsize=9)
            ax.set_ylabel("success %", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(
        "success rate, 95 % Wilson interval\nblack dash: the paper (PyBullet + SAC); ×: unsupported", fontsize=9
    )
    return _save(plt, fig, path)


def _gqs(plt, cells: list[Cell], path: Path) -> Path:
    """GQS of the executed contact sets per method, one panel per gripper (every backend and IK solver pooled
    into one box per method and backend), with the 0.75 force-closure line."""
    from egbench.results.report import FORCE_CLOSURE_GQS

    grippers = sorted({f"{c.gripper}/{c.arm}" for c in cells})
    sims = _ordered({c.simulator for c in cells}, BACKEND_ORDER)
    methods = _methods(cells)
    fig, axes = _grid(plt, 1, len(grippers), max(3.0, 0.55 * len(methods) * len(sims) + 1), 3.2)
    for g, gripper in enumerate(grippers):
        ax = axes[0][g]
        data, labels = [], []
        for method in methods:
            for sim in sims:
                values = [
                    v
                    for c in cells
                    if (f"{c.gripper}/{c.arm}", _method(c), c.simulator) == (gripper, method, sim)
                    for v in c.gqs_values()
                ]
                data.append(values if values else [math.nan])
                labels.append(f"{method}\n{sim}")
        ax.boxplot(data, showfliers=True, widths=0.6)
        for k, values in enumerate(data):
            if values and not math.isnan(values[0]):
                ax.plot([k + 1] * len(values), values, "o", ms=2, alpha=0.4, color="tab:blue")
        ax.axhline(FORCE_CLOSURE_GQS, color="tab:red", ls="--", lw=0.8)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=6, rotation=90)
        ax.set_ylim(0, 1.02)
        ax.set_title(gripper, fontsize=9)
        ax.set_ylabel("GQS of the executed set", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(
        f"GQS of executed sets (dashed: {FORCE_CLOSURE_GQS}, force closure)\nIK solvers pooled per box", fontsize=9
    )
    return _save(plt, fig, path)


def _failures(plt, cells: list[Cell], path: Path) -> Path:
    """Outcome counts (success, each failure reason, errors) per cell, stacked, one panel per backend."""
    sims = _ordered({c.simulator for c in cells}, BACKEND_ORDER)
    reasons = sorted({r for c in cells for r in (*c.summary.failures, *c.summary.errors)})
    outcomes = ["success", *reasons]
    per_sim = {
        s: sorted((c for c in cells if c.simulator == s), key=lambda c: (c.gripper, _method(c), c.ik_solver))
        for s in sims
    }
    tallest = max(len(v) for v in per_sim.values())
    fig, axes = _grid(plt, 1, len(sims), 4.2, max(2.5, 0.22 * tallest + 1.2))
    for j, sim in enumerate(sims):
        ax = axes[0][j]
        chosen = per_sim[sim]
        labels = [f"{c.gripper} {_method(c)} {c.ik_solver}" for c in chosen]
        left = [0] * len(chosen)
        for k, outcome in enumerate(outcomes):
            counts = [
                c.summary.successes
                if outcome == "success"
                else c.summary.failures.get(outcome, 0) + c.summary.errors.get(outcome, 0)
                for c in chosen
            ]
            colour = "tab:green" if outcome == "success" else FAILURE_COLOURS[(k - 1) % len(FAILURE_COLOURS)]
            ax.barh(range(len(chosen)), counts, left=left, color=colour, label=outcome)
            left = [a + b for a, b in zip(left, counts, strict=True)]
        ax.set_yticks(range(len(chosen)), labels, fontsize=6)
        ax.invert_yaxis()
        ax.set_xlabel("trials", fontsize=8)
        ax.set_title(sim, fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0][-1].legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0))  # beside, not over bars
    fig.suptitle("outcomes per cell", fontsize=9)
    return _save(plt, fig, path)


def _ik_error(plt, cells: list[Cell], path: Path) -> Path:
    """IK error of executed trials (mean per-finger distance, mm, as the protocol defines it) per gripper and IK
    solver, backends and methods pooled."""
    grippers = sorted({f"{c.gripper}/{c.arm}" for c in cells})
    iks = _ordered({c.ik_solver for c in cells}, IK_ORDER)
    sims = _ordered({c.simulator for c in cells}, BACKEND_ORDER)
    fig, axes = _grid(plt, 1, len(grippers), max(3.0, 0.5 * len(iks) * len(sims) + 1), 3.0)
    for g, gripper in enumerate(grippers):
        ax = axes[0][g]
        data, labels = [], []
        for ik in iks:
            for sim in sims:
                values = [
                    v
                    for c in cells
                    if (f"{c.gripper}/{c.arm}", c.ik_solver, c.simulator) == (gripper, ik, sim)
                    for v in c.ik_errors()
                ]
                data.append(values if values else [math.nan])
                labels.append(f"{ik}\n{sim}")
        ax.boxplot(data, showfliers=True, widths=0.6)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=6, rotation=90)
        ax.set_title(gripper, fontsize=9)
        ax.set_ylabel("IK error (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("IK error of executed trials\n(mean per finger; methods pooled)", fontsize=9)
    return _save(plt, fig, path)


def _pssn(plt, progress: list[tuple[str, list[dict[str, Any]]]], path: Path) -> Path:
    """Test Top-1 / Top-10 per epoch of each PSSN stage, one line per training run (solid Top-1, dashed Top-10)."""
    stages = ("stage1", "stage2", "stage3")
    fig, axes = _grid(plt, 1, len(stages), 3.2, 2.8)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, stage in enumerate(stages):
        ax = axes[0][j]
        for k, (label, rows) in enumerate(progress):
            chosen = [r for r in rows if r["phase"] == stage and r["test_top1"] not in ("", None)]
            if not chosen:
                continue
            epochs = [int(r["epoch"]) for r in chosen]
            colour = colours[k % len(colours)]
            ax.plot(epochs, [100 * float(r["test_top1"]) for r in chosen], "-", color=colour, label=f"{label} Top-1")
            ax.plot(epochs, [100 * float(r["test_top10"]) for r in chosen], "--", color=colour, label=f"{label} Top-10")
        ax.set_title(stage.replace("stage", "stage "), fontsize=9)
        ax.set_xlabel("epoch", fontsize=8)
        ax.set_ylabel("test accuracy %", fontsize=8)
        ax.set_ylim(0, 100)
        ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=6)
    fig.suptitle("PSSN accuracy per epoch (within 5 mm of a ground-truth point)", fontsize=9)
    return _save(plt, fig, path)
