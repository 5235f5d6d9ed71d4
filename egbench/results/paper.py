"""``egbench report``: a run's results shaped like the EfficientGrasp paper's Table III (Li et al., RA-L 2023), with
the paper's numbers beside ours, CSV tables, PNG plots and an index of recordings.

The rows are grouped once, by ``egbench.results.report.group_rows`` (names + configuration, the protocol
included), exactly as ``egbench results`` groups them; this module only lays the groups out. Plots are in
``egbench.results.plots`` (matplotlib, imported only when a report is written).
"""

from __future__ import annotations

import collections
import csv
import dataclasses
import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from egbench.errors import StoreError
from egbench.results.report import (
    FORCE_CLOSURE_GQS,
    UNSUPPORTED,
    GroupSummary,
    group_rows,
    is_error,
    last_run_rows,
    mixed,
    notes,
    success_cell,
    summarise,
)
from egbench.trial.types import RERUN_FAILURES

# The paper's Table III, simulation rows (PyBullet, the UR5, the SAC IK, 16 YCB objects × 5 poses = 80 trials per
# gripper): (success rate %, mean GQS of executed sets); None where the paper shows "Failed (0)" and "--".
PAPER_SETUP = "PyBullet, UR5, SAC IK, 16 YCB objects × 5"
PAPER_TABLE3: dict[tuple[str, str], tuple[float, float | None]] = {
    ("robotiq_3f", "unigrasp"): (81.3, 0.8188),
    ("robotiq_3f", "efficientgrasp"): (85.0, 0.8387),
    ("barrett_bh8_280", "unigrasp"): (85.0, 0.8170),
    ("barrett_bh8_280", "efficientgrasp"): (87.5, 0.8518),
    ("ruth", "unigrasp"): (0.0, None),  # "Failed (0)": UniGrasp cannot represent the closed loops
    ("ruth", "efficientgrasp"): (83.8, 0.8587),
}
PAPER_FAILED = {("ruth", "unigrasp")}
METHOD_ORDER = ("efficientgrasp", "unigrasp", "random")
CONFIDENCE = 0.95
CI_METHOD = "wilson"  # scipy.stats.binomtest(...).proportion_ci(method="wilson")


def binomial_ci(successes: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The Wilson score interval of a success rate (scipy's ``binomtest(...).proportion_ci(method="wilson")``);
    (nan, nan) for no trials."""
    if trials <= 0:
        return math.nan, math.nan
    from scipy.stats import binomtest

    ci = binomtest(successes, trials).proportion_ci(confidence_level=confidence, method=CI_METHOD)
    return float(ci.low), float(ci.high)


@dataclasses.dataclass
class Cell:
    """One gripper × method of one (protocol, backend, IK solver) table, with its rows."""

    summary: GroupSummary
    rows: list[dict[str, Any]]
    label: str = ""  # the method as plots name it: generator[/protocol][@config], where the run needs them apart

    @property
    def simulator(self) -> str:
        return self.summary.key[0]

    @property
    def gripper(self) -> str:
        return self.summary.key[1]

    @property
    def arm(self) -> str:
        return self.summary.key[2]

    @property
    def generator(self) -> str:
        return self.summary.key[3]

    @property
    def ik_solver(self) -> str:
        return self.summary.key[4]

    @property
    def protocol(self) -> str:
        return self.summary.protocol

    @property
    def ci(self) -> tuple[float, float]:
        return binomial_ci(self.summary.successes, self.summary.trials)

    @property
    def unsupported(self) -> bool:
        return success_cell(self.summary) == "failed (0)"

    def gqs_values(self) -> list[float]:
        return [r["gqs"] for r in self.rows if _finite(r["gqs"]) and not is_error(r["failure"])]

    def ik_errors(self) -> list[float]:
        return [r["ik_error_mm"] for r in self.rows if _finite(r["ik_error_mm"]) and not is_error(r["failure"])]


def _finite(value: Any) -> bool:
    return value is not None and not (isinstance(value, float) and math.isnan(value))


def cells(rows: Iterable[dict[str, Any]]) -> list[Cell]:
    """Every group of ``egbench results``, each with its rows (the same grouping, once)."""
    rows = list(rows)
    groups, _ = group_rows(rows)
    summaries = summarise(rows)
    by_key = {(*s.key, s.config): s for s in summaries}
    out = [Cell(by_key[key], rs) for key, rs in groups.items()]
    protocols = {c.protocol for c in out}
    configs: dict[tuple[str, ...], set[str]] = collections.defaultdict(set)
    for c in out:
        configs[(*c.summary.key, c.protocol)].add(c.summary.config)
    for c in out:
        c.label = c.generator + (f"/{c.protocol}" if len(protocols) > 1 else "")
        if len(configs[(*c.summary.key, c.protocol)]) > 1:
            c.label += f"@{c.summary.config}"
    return out


def _order(value: str, order: tuple[str, ...]) -> tuple[int, str]:
    return (order.index(value) if value in order else len(order), value)


ALL_BACKENDS = "all backends"


def pooled_cells(all_cells: list[Cell]) -> list[Cell]:
    """Per protocol, IK solver, gripper and method, the cells of every backend added up (simulator
    ``ALL_BACKENDS``); none for a protocol run on one backend. The same trial seeds meet each backend, so this is the
    same objects and poses counted once per backend."""
    simulators: dict[str, set[str]] = collections.defaultdict(set)  # per protocol
    for c in all_cells:
        simulators[c.protocol].add(c.simulator)
    groups: dict[tuple[str, ...], list[Cell]] = collections.defaultdict(list)
    for c in all_cells:
        if len(simulators[c.protocol]) > 1:
            groups[(c.protocol, c.ik_solver, c.gripper, c.arm, c.label)].append(c)
    out = []
    for (protocol, ik, gripper, arm, label), members in sorted(groups.items()):
        summaries = [c.summary for c in members]
        rows = [r for c in members for r in c.rows]
        gqs = [g for c in members for g in c.gqs_values()]
        ik_errors = [e for c in members for e in c.ik_errors()]
        failures: collections.Counter[str] = collections.Counter()
        errors: collections.Counter[str] = collections.Counter()
        for s in summaries:
            failures.update(s.failures)
            errors.update(s.errors)
        summary = GroupSummary(
            key=(ALL_BACKENDS, gripper, arm, members[0].generator, ik),
            trials=sum(s.trials for s in summaries),
            successes=sum(s.successes for s in summaries),
            mean_gqs=sum(gqs) / len(gqs) if gqs else math.nan,
            mean_ik_error_mm=sum(ik_errors) / len(ik_errors) if ik_errors else math.nan,
            failures=dict(failures),
            errors=dict(errors),
            config="+".join(sorted(s.config for s in summaries)),
            configuration={"protocol": {"name": protocol}},
            executed=sum(s.executed for s in summaries),
            force_closure=sum(s.force_closure for s in summaries),
        )
        out.append(Cell(summary, rows, label))
    return out


def table_keys(all_cells: list[Cell]) -> list[tuple[str, str, str]]:
    """(protocol, simulator, IK solver) of each Table III, the paper's engine first, all backends pooled last."""
    keys = {(c.protocol, c.simulator, c.ik_solver) for c in all_cells}
    sims = ("pybullet", "mujoco", "sapien", ALL_BACKENDS)
    iks = ("sac", "analytic")
    return sorted(keys, key=lambda k: (k[0], _order(k[1], sims), _order(k[2], iks)))


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{100 * x:.1f}"


def _gqs(s: GroupSummary) -> str:
    return "-" if math.isnan(s.mean_gqs) else f"{s.mean_gqs:.3f}"


def _fc(s: GroupSummary) -> str:
    return f"{s.force_closure}/{s.executed}" if s.executed else "-"


def _paper(gripper: str, generator: str) -> tuple[str, str]:
    if (gripper, generator) in PAPER_FAILED:
        return "failed (0)", "-"
    value = PAPER_TABLE3.get((gripper, generator))
    if value is None:
        return "", ""
    return f"{value[0]:.1f}", "-" if value[1] is None else f"{value[1]:.4f}"


def _label(c: Cell, with_config: bool) -> str:
    return f"{c.generator}@{c.summary.config}" if with_config else c.generator


def table3_markdown(all_cells: list[Cell], key: tuple[str, str, str]) -> str:
    """One Table III: a row per gripper, per method success rate (95 % Wilson interval), mean GQS of executed sets,
    executed sets with GQS ≥ 0.75, and the paper's two numbers."""
    protocol, simulator, ik = key
    chosen = [c for c in all_cells if (c.protocol, c.simulator, c.ik_solver) == key]
    with_config = simulator != ALL_BACKENDS and bool(mixed([c.summary for c in chosen]))
    header = [
        "gripper",
        "arm",
        "method",
        "trials",
        "success % (95 % CI)",
        "mean GQS (executed)",
        f"GQS ≥ {FORCE_CLOSURE_GQS}",
        "paper success %",
        "paper mean GQS",
    ]
    title = f"### {simulator} · IK {ik} · protocol {protocol}"
    if simulator == ALL_BACKENDS:
        title += " (the backends' cells added up: the same objects and poses once per backend)"
    lines = [
        title,
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    chosen.sort(key=lambda c: (c.gripper, c.arm, _order(c.generator, METHOD_ORDER), c.summary.config))
    for c in chosen:
        s = c.summary
        low, high = c.ci
        success = success_cell(s)
        if success.endswith("%"):
            success = f"{100 * s.success_rate:.1f} ({_pct(low)}–{_pct(high)})"
        paper_success, paper_gqs = _paper(c.gripper, c.generator)
        lines.append(
            "| "
            + " | ".join(
                [
                    c.gripper,
                    c.arm,
                    _label(c, with_config),
                    str(s.trials),
                    success,
                    _gqs(s),
                    _fc(s),
                    paper_success,
                    paper_gqs,
                ]
            )
            + " |"
        )
    return "\n".join(lines)


CSV_COLUMNS = (
    "protocol",
    "simulator",
    "ik_solver",
    "gripper",
    "arm",
    "generator",
    "config",
    "trials",
    "successes",
    "success_rate",
    "ci_low",
    "ci_high",
    "executed",
    "mean_gqs_executed",
    "force_closure_executed",
    "force_closure_share",
    "mean_ik_error_mm",
    "unsupported",
    "errors",
    "paper_success_pct",
    "paper_mean_gqs",
)


def csv_rows(all_cells: list[Cell]) -> list[dict[str, Any]]:
    out = []
    for c in all_cells:
        s = c.summary
        low, high = c.ci
        paper = PAPER_TABLE3.get((c.gripper, c.generator))
        out.append(
            {
                "protocol": c.protocol,
                "simulator": c.simulator,
                "ik_solver": c.ik_solver,
                "gripper": c.gripper,
                "arm": c.arm,
                "generator": c.generator,
                "config": s.config,
                "trials": s.trials,
                "successes": s.successes,
                "success_rate": _num(s.success_rate if s.trials else math.nan),
                "ci_low": _num(low),
                "ci_high": _num(high),
                "executed": s.executed,
                "mean_gqs_executed": _num(s.mean_gqs),
                "force_closure_executed": s.force_closure,
                "force_closure_share": _num(s.force_closure / s.executed if s.executed else math.nan),
                "mean_ik_error_mm": _num(s.mean_ik_error_mm),
                "unsupported": int(c.unsupported),
                "errors": sum(s.errors.values()),
                "paper_success_pct": "" if paper is None else paper[0],
                "paper_mean_gqs": "" if paper is None or paper[1] is None else paper[1],
            }
        )
    return out


def _num(x: float) -> str:
    return "" if math.isnan(x) else f"{x:.6g}"


def write_csv(path: Path, columns: Iterable[str], rows: list[dict[str, Any]]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns))
        writer.writeheader()
        writer.writerows(rows)


def failure_csv_rows(all_cells: list[Cell]) -> list[dict[str, Any]]:
    out = []
    for c in all_cells:
        counts = {**c.summary.failures, **c.summary.errors, "success": c.summary.successes}
        for reason, n in sorted(counts.items()):
            if n:
                out.append(
                    {
                        "protocol": c.protocol,
                        "simulator": c.simulator,
                        "ik_solver": c.ik_solver,
                        "gripper": c.gripper,
                        "generator": c.generator,
                        "config": c.summary.config,
                        "outcome": reason,
                        "count": n,
                    }
                )
    return out


@dataclasses.dataclass
class Claim:
    claim: str  # what the paper's Table III says
    where: tuple[str, str, str]  # (protocol, simulator, IK solver): the table it was checked on
    held: bool | None  # None: the run does not hold the cells to judge it
    evidence: str

    @property
    def verdict(self) -> str:
        return {True: "yes", False: "no", None: "n/a"}[self.held]


CLAIMS = (
    "EfficientGrasp ≥ UniGrasp on robotiq_3f",
    "EfficientGrasp ≥ UniGrasp on barrett_bh8_280",
    "UniGrasp fails on RUTH (every trial unsupported_gripper)",
    "EfficientGrasp in the 80s on robotiq_3f (paper 85.0 %)",
    "EfficientGrasp in the 80s on barrett_bh8_280 (paper 87.5 %)",
    "EfficientGrasp in the 80s on ruth (paper 83.8 %)",
)


def _pooled(all_cells: list[Cell], where: tuple[str, str, str], **names: str) -> tuple[int, int]:
    chosen = [
        c
        for c in all_cells
        if (c.protocol, c.simulator, c.ik_solver) == where and all(getattr(c, k) == v for k, v in names.items())
    ]
    return sum(c.summary.successes for c in chosen), sum(c.summary.trials for c in chosen)


def claims(all_cells: list[Cell]) -> list[Claim]:
    """The paper's Table III orderings (``CLAIMS``), checked on every (protocol, backend, IK) table of the run."""
    out = []
    for where in table_keys(all_cells):
        for gripper, claim in zip(("robotiq_3f", "barrett_bh8_280"), CLAIMS[:2], strict=True):
            e_k, e_n = _pooled(all_cells, where, gripper=gripper, generator="efficientgrasp")
            u_k, u_n = _pooled(all_cells, where, gripper=gripper, generator="unigrasp")
            if not e_n or not u_n:
                out.append(Claim(claim, where, None, "not run"))
                continue
            overlap = _overlap(binomial_ci(e_k, e_n), binomial_ci(u_k, u_n))
            tie = e_k * u_n == u_k * e_n
            evidence = f"{e_k}/{e_n} vs {u_k}/{u_n}" + (", a tie" if tie else "" if overlap else ", intervals apart")
            out.append(Claim(claim, where, e_k / e_n >= u_k / u_n, evidence))
        ruth = [
            c
            for c in all_cells
            if c.gripper == "ruth" and c.generator == "unigrasp" and (c.protocol, c.simulator, c.ik_solver) == where
        ]
        n = sum(c.summary.trials for c in ruth)
        k = sum(c.summary.failures.get(UNSUPPORTED, 0) for c in ruth)
        out.append(Claim(CLAIMS[2], where, k == n if n else None, f"{k}/{n} unsupported" if n else "not run"))
        for gripper, claim in zip(("robotiq_3f", "barrett_bh8_280", "ruth"), CLAIMS[3:], strict=True):
            k, n = _pooled(all_cells, where, gripper=gripper, generator="efficientgrasp")
            if not n:
                out.append(Claim(claim, where, None, "not run"))
                continue
            low, high = binomial_ci(k, n)
            out.append(Claim(claim, where, 0.8 <= k / n < 0.9, f"{100 * k / n:.1f} % (CI {_pct(low)}–{_pct(high)})"))
    return out


def claims_markdown(checked: list[Claim]) -> list[str]:
    """A row per claim, a column per (backend · IK [· protocol]) table: yes/no and the counts."""
    wheres = list(dict.fromkeys(c.where for c in checked))
    protocols = {w[0] for w in wheres}
    names = [f"{sim} · {ik}" + (f" · {protocol}" if len(protocols) > 1 else "") for protocol, sim, ik in wheres]
    by = {(c.claim, c.where): c for c in checked}
    lines = ["| claim | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for claim in CLAIMS:
        cells_ = [by.get((claim, w)) for w in wheres]
        lines.append(f"| {claim} | " + " | ".join(f"**{c.verdict}** {c.evidence}" if c else "" for c in cells_) + " |")
    return lines


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[0] <= b[1] and b[0] <= a[1]


def recording_links(all_cells: list[Cell], run_dir: Path, report_dir: Path, per_cell: int = 2) -> list[str]:
    """Markdown lines: per cell, up to ``per_cell`` successful and failed trials with a recording, as paths
    relative to the report's folder (the recordings stay in the run directory)."""
    lines = []
    for c in all_cells:
        with_rec = [r for r in c.rows if r["recording"] and not is_error(r["failure"])]
        ok = [r for r in with_rec if r["success"]][:per_cell]
        bad = [r for r in with_rec if not r["success"]][:per_cell]
        if not ok and not bad:
            continue

        def link(r: dict[str, Any]) -> str:
            # abspath, not resolve: a run folder that is a symlink keeps its name in the link
            target = os.path.relpath(os.path.abspath(run_dir / r["recording"]), os.path.abspath(report_dir))
            what = "success" if r["success"] else r["failure"]
            return f"[{r['object_name']} #{r['trial_index']} {what}]({Path(target).as_posix()})"

        name = f"{c.simulator} · {c.ik_solver} · {c.gripper} · {c.generator} ({c.protocol})"
        lines.append(f"- {name}: " + ", ".join(link(r) for r in [*ok, *bad]))
    return lines


@dataclasses.dataclass
class Report:
    index: Path
    files: list[Path]
    cells: list[Cell]
    claims: list[Claim]


def load_rows(run_dir: Path, all_: bool = False) -> tuple[list[dict[str, Any]], int, dict[str, Any]]:
    """The rows of the run in ``run_dir`` (the configurations last run, unless ``all_``); one-line errors for a
    missing, empty or foreign store (``ResultStore``) and for a store without trials."""
    from egbench.results.store import ResultStore

    store = ResultStore(run_dir, create=False)
    try:
        meta = store.meta()
        rows, hidden = last_run_rows(store.rows(), {} if all_ else meta)
    finally:
        store.close()
    if not rows:
        raise StoreError(f"{run_dir}: the results store holds no trials; run a suite into it first")
    return rows, hidden, meta


def build_report(
    run_dir: Path,
    out: Path,
    training: list[tuple[str, Path]] | None = None,
    notes_file: Path | None = None,
    all_: bool = False,
    per_cell: int = 2,
) -> Report:
    """Write ``out/index.md``, ``table3.csv``, ``failures.csv`` and the PNG plots for the run in ``run_dir``.
    ``training``: (label, progress CSV) of PSSN training runs to plot accuracy per epoch from. ``notes_file``: a
    Markdown file put at the top of the index (the commands, the reading of the results)."""
    from egbench.results import plots

    run_dir = Path(run_dir)
    out = Path(out)
    rows, hidden, _ = load_rows(run_dir, all_)
    progress = [(label, plots.read_progress(path)) for label, path in training or []]
    intro = notes_file.read_text() if notes_file is not None else None
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StoreError(f"{out}: cannot create the report folder ({exc.strerror})") from exc
    all_cells = cells(rows)
    tables = all_cells + pooled_cells(all_cells)  # the tables and claims also pool the backends
    files = []

    table_csv = out / "table3.csv"
    write_csv(table_csv, CSV_COLUMNS, csv_rows(tables))
    failures_csv = out / "failures.csv"
    write_csv(
        failures_csv,
        ("protocol", "simulator", "ik_solver", "gripper", "generator", "config", "outcome", "count"),
        failure_csv_rows(all_cells),
    )
    files += [table_csv, failures_csv]
    pngs = plots.write_plots(all_cells, out, progress)
    files += pngs
    checked = claims(tables)

    suites = sorted({r["suite"] for r in rows})
    objects = sorted({(r["object_set"], r["object_name"]) for r in rows})
    poses = sorted({r["trial_index"] for r in rows})
    errors = sum(1 for r in rows if is_error(r["failure"]))
    budget = sum(1 for r in rows if r["failure"] in RERUN_FAILURES)
    lines = ["# egbench report: Table III of EfficientGrasp (Li et al., RA-L 2023), reproduced", ""]
    if intro:
        lines += [intro.rstrip(), ""]
    lines += [
        "## The run",
        "",
        f"- store: `{run_dir / 'results.sqlite'}`; suite(s): {', '.join(suites)}; {len(rows)} trials "
        f"({errors} ended in an error and are not counted) over {len(objects)} objects × {len(poses)} poses",
        f"- protocols: {', '.join(sorted({c.protocol for c in all_cells}))}",
        f"- success rates count trials with an outcome; 95 % intervals are Wilson score intervals "
        f"(`scipy.stats.binomtest(k, n).proportion_ci(method='{CI_METHOD}')`)",
        f"- mean GQS is over the executed contact sets only (the trials that got past the IK), as the paper reports "
        f"it; `GQS ≥ {FORCE_CLOSURE_GQS}` counts the executed sets at or above the paper's force-closure threshold",
        f"- the paper's numbers (Table III) are from its setup ({PAPER_SETUP}); they stand beside every table "
        "for reference, but only the PyBullet · sac table is the paper's configuration",
        *[f"- note: {line}" for line in notes([c.summary for c in all_cells], hidden)],
        *(
            [
                f"- note: {budget} trials ran past a wall-clock budget ({', '.join(RERUN_FAILURES)}); they count as "
                "failures here, and the next `egbench run` of the suite runs them again"
            ]
            if budget
            else []
        ),
        "",
        "## The paper's claims, checked",
        "",
        'Success counts are successes/trials; "intervals apart": the two 95 % intervals do not overlap (else the '
        "ordering may be chance).",
        "",
        *claims_markdown(checked),
        "",
        "## Table III",
        "",
        "CSV: [table3.csv](table3.csv) (every cell, with the interval, executed sets and the paper's numbers), "
        "[failures.csv](failures.csv) (outcome counts per cell).",
        "",
    ]
    for key in table_keys(tables):
        lines += [table3_markdown(tables, key), ""]
    lines += ["## Plots", ""]
    lines += [f"![{p.stem}]({p.name})" for p in pngs]
    if not progress:
        lines += ["", "(no PSSN training log given: `--training PATH` plots its accuracy per epoch)"]
    links = recording_links(all_cells, run_dir, out, per_cell)
    lines += ["", "## Recordings", ""]
    if links:
        lines += [
            f"A few successful and failed trials per cell (rerun `.rrd`, paths relative to this folder; they stay in "
            f"the run directory): `rerun FILE` opens one, `egbench view {run_dir}` filters them.",
            "",
            *links,
        ]
    else:
        lines += ["The run wrote no recordings (`egbench run --no-record`)."]
    index = out / "index.md"
    index.write_text("\n".join(lines) + "\n")
    return Report(index, [index, *files], all_cells, checked)


def parse_training(value: str) -> tuple[str, Path]:
    """``LABEL=PATH`` or ``PATH``: a progress CSV, or a folder holding one (``progress.csv`` or
    ``*_progress.csv``, e.g. a shipped checkpoints folder); the label defaults to the plugin or folder name."""
    label, sep, path_text = value.partition("=")
    path = Path(path_text if sep else value)
    if path.is_dir():
        found = sorted([*path.glob("progress.csv"), *path.glob("*_progress.csv")])
        if not found:
            raise StoreError(f"--training {value}: no progress.csv or *_progress.csv in {path}")
        csv_path = found[0]
    elif path.is_file():
        csv_path = path
    else:
        raise StoreError(f"--training {value}: {path} does not exist")
    if not sep:
        folder = csv_path.parent
        label = folder.parent.name if folder.name == "checkpoints" else folder.name
        label = label.removeprefix("egbench_")
    return label, csv_path
