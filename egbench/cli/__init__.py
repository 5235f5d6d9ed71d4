"""The ``egbench`` command line. Commands parse arguments and call library functions.

Errors from egbench print as one line (exit 2 for bad input, 1 for runtime failures); ``EGBENCH_DEBUG=1`` shows
the traceback.
"""

from __future__ import annotations

import os
import shutil
import signal
import sys
from pathlib import Path
from typing import Annotated

import typer

from egbench.cli.ik import eval_app, train_app
from egbench.errors import EgbenchError

app = typer.Typer(
    name="egbench",
    help="Benchmark grasp synthesis for multi-fingered hands across simulators.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _console():
    from rich.console import Console

    # Piped output (CI logs, files) gets a width that fits the results table instead of 80 columns.
    return Console() if sys.stdout.isatty() else Console(width=200)


@app.command()
def run(
    suite: Annotated[Path, typer.Argument(help="suite YAML file")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="output directory (default: the suite's)")] = None,
    workers: Annotated[int | None, typer.Option(min=1, help="worker processes (default: the suite's)")] = None,
    record: Annotated[bool, typer.Option("--record/--no-record", help="write a rerun .rrd per trial")] = True,
    limit: Annotated[int | None, typer.Option(min=0, help="run at most this many unfinished trials")] = None,
    executor: Annotated[
        str, typer.Option(help="'local' (this process or a process pool) or 'ray' (a Ray cluster; the ray extra)")
    ] = "local",
    address: Annotated[
        str | None,
        typer.Option(
            help="the Ray cluster to run on (ray://HOST:10001, HOST:6379 or auto); default: start a local one"
        ),
    ] = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="start a clean store: the output directory is moved aside, not deleted")
    ] = False,
) -> None:
    """Run a suite; trials already in the output directory's store are skipped, unless their plugins changed."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from egbench.backend.logs import logs_in
    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry
    from egbench.results.report import last_run_rows, notes, recording_notes, render_table, summarise
    from egbench.results.runner import run_suite, sigterm_interrupts
    from egbench.results.store import ResultStore, move_aside

    loaded = load_suite(suite)
    out_dir = loaded.output_dir(out)
    registry = Registry.default()
    console = _console()
    if fresh:
        expand(loaded, registry)  # a suite that does not validate moves nothing
        moved = move_aside(out_dir)
        if moved is not None:
            console.print(f"--fresh: moved the previous results to {moved}", markup=False, highlight=False)
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("success {task.fields[success]}"),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        transient=False,
    )
    state = {"task": None, "ok": 0, "n": 0}

    def on_start(total: int, skipped: int) -> None:
        console.print(f"{loaded.suite.name}: {total} trials, {skipped} already finished in {out_dir}")
        state["task"] = progress.add_task(loaded.suite.name, total=total - skipped, success="-")

    no_recording: list[tuple[str, str]] = []

    def on_result(result) -> None:
        if error := result.details.get("recording_error"):
            no_recording.append((result.trial_id, error))
            console.print(f"warning: trial {result.trial_id}: no recording: {error}", markup=False, highlight=False)
        state["n"] += 1
        state["ok"] += int(result.success)
        progress.update(state["task"], advance=1, success=f"{state['ok']}/{state['n']}")

    with sigterm_interrupts() as termination, progress, logs_in(out_dir):
        summary = run_suite(
            loaded,
            out_dir,
            registry,
            workers=workers,
            record=record,
            on_result=on_result,
            on_start=on_start,
            limit=limit,
            executor=executor,
            address=address,
            on_note=lambda line: console.print(line, markup=False, highlight=False),
        )
    console.print(f"ran {summary.ran} new trials ({summary.succeeded} succeeded), skipped {summary.skipped}")
    store = ResultStore(out_dir, create=False)
    meta = store.meta()
    rows, hidden = last_run_rows(store.rows(), meta)
    store.close()
    summaries = summarise(rows)
    console.print(render_table(summaries))
    for line in [*notes(summaries, hidden), *_plugin_code_note(rows, meta), *recording_notes(no_recording)]:
        console.print(line, markup=False, highlight=False)
    console.print(f"results: {out_dir / 'results.sqlite'}")
    if summary.errors:
        console.print(
            f"{summary.errors} trials ended in an error (see `egbench results {out_dir}`); they are not counted as "
            "finished and run again next time:"
        )
        for message, count in summary.error_messages.most_common():
            console.print(f"  {count}× {message}", markup=False, highlight=False)
    if summary.interrupted:
        how = "SIGTERM" if termination.received else "Ctrl-C"
        console.print(f"interrupted ({how}): every finished trial is stored; run the same command again to resume")
        raise typer.Exit(128 + (signal.SIGTERM if termination.received else signal.SIGINT))
    if summary.errors:
        raise typer.Exit(1)


def _plugin_code_note(rows, meta) -> list[str]:
    from egbench.results.report import other_plugin_code

    n = other_plugin_code(rows, meta)
    if not n:
        return []
    return [
        f"{n} stored trials were made by other plugin code than the last run's; running the suite again redoes them"
    ]


@app.command()
def validate(suite: Annotated[Path, typer.Argument(help="suite YAML file")]) -> None:
    """Check a suite (schema, plugin names and options) and print how many trials it expands to."""
    from egbench.config.suite import expand, load_suite
    from egbench.registry import Registry

    loaded = load_suite(suite)
    specs = expand(loaded, Registry.default())
    s = loaded.suite
    plans = len(s.simulators) * len(s.grippers) * len(s.generators) * len(s.ik_solvers) * len(s.protocols)
    protocols = f" × {len(s.protocols)} protocols" if len(s.protocols) > 1 else ""
    typer.echo(
        f"{suite}: ok, {len(specs)} trials ({len(s.simulators)} simulators × {len(s.grippers)} grippers × "
        f"{len(s.generators)} generators × {len(s.ik_solvers)} IK solvers × "
        f"{len(specs) // max(1, plans)} object trials{protocols})"
    )


@app.command()
def results(
    out: Annotated[Path, typer.Argument(help="output directory of a run")],
    markdown: Annotated[bool, typer.Option(help="print a Markdown table")] = False,
    failures: Annotated[int, typer.Option(help="list this many failed trials with their recordings")] = 10,
    all_: Annotated[
        bool, typer.Option("--all", help="also trials of configurations the suite last run into DIR did not have")
    ] = False,
) -> None:
    """Summarise a run: trials, success rate, mean GQS, IK error, failure reasons and errors per configuration."""
    from egbench.results.report import (
        failure_rows,
        last_run_rows,
        notes,
        recording_failures,
        recording_notes,
        render_table,
        summarise,
        to_markdown,
    )
    from egbench.results.store import ResultStore

    store = ResultStore(out, create=False)
    meta = store.meta()
    rows, hidden = last_run_rows(store.rows(), {} if all_ else meta)
    store.close()
    summaries = summarise(rows)
    if markdown:
        typer.echo(to_markdown(summaries))
    else:
        _console().print(render_table(summaries))
    for line in [*notes(summaries, hidden), *_plugin_code_note(rows, meta), *recording_notes(recording_failures(rows))]:
        typer.echo(line)
    failed = failure_rows(rows)
    if failed and failures:
        typer.echo(f"failed trials ({len(failed)}; first {min(failures, len(failed))}):")
        for r in failed[:failures]:
            where = out / r["recording"] if r["recording"] else "(no recording)"
            typer.echo(f"  {r['trial_id']}  {r['failure']}  {where}")


@app.command()
def compare(
    outs: Annotated[
        list[Path],
        typer.Argument(
            metavar="DIR...",
            help="output directory of a run over several simulators (or protocols, generators, IK solvers); several "
            "are pooled, e.g. one suite run at several seeds: each trial is paired within its own run",
        ),
    ],
    markdown: Annotated[bool, typer.Option(help="print Markdown tables")] = False,
    all_: Annotated[
        bool, typer.Option("--all", help="also trials of configurations the suite last run into DIR did not have")
    ] = False,
    by: Annotated[
        str | None,
        typer.Option(
            help="columns: 'simulator', 'protocol', 'generator' or 'ik_solver' (default: protocol for one simulator "
            "and several)"
        ),
    ] = None,
) -> None:
    """Backends (or protocols, generators, IK solvers) side by side: success per configuration, failures, paired
    outcomes with a McNemar test of their difference, and physics settings."""
    from egbench.errors import StoreError
    from egbench.results.compare import BY, compare_backends, protocol_name, render_tables, to_markdown
    from egbench.results.report import last_run_rows
    from egbench.results.store import ResultStore

    rows, hidden, where = [], 0, {}
    for out in outs:
        store = ResultStore(out, create=False)
        kept, left_out = last_run_rows(store.rows(), {} if all_ else store.meta())
        store.close()
        for r in kept:
            if r["trial_id"] in where:
                raise StoreError(
                    f"{out}: trial {r['trial_id']} is stored in {where[r['trial_id']]} too; pool runs of different "
                    "trials (another suite name or seed)"
                )
            where[r["trial_id"]] = out
        rows += kept
        hidden += left_out
    if by is None:
        import json

        protocols = {protocol_name(json.loads(r["spec_json"])) for r in rows}
        by = "protocol" if len({r["simulator"] for r in rows}) == 1 and len(protocols) > 1 else "simulator"
    if by not in BY:
        raise typer.BadParameter(f"{by!r}: one of {', '.join(BY)}", param_hint="--by")
    comparison = compare_backends(rows, by=by)
    if markdown:
        typer.echo(to_markdown(comparison))
    else:
        console = _console()
        for table in render_tables(comparison):
            console.print(table)
    for line in comparison.notes(hidden):
        typer.echo(line)


@app.command()
def report(
    run_dir: Annotated[Path, typer.Argument(help="output directory of a run (holds results.sqlite)")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="report folder (default: DIR/report)")] = None,
    training: Annotated[
        list[str] | None,
        typer.Option(
            help="[LABEL=]PATH of a PSSN training log (progress.csv, or a folder with one, e.g. a checkpoints "
            "folder): plots its accuracy per epoch; repeatable"
        ),
    ] = None,
    notes_file: Annotated[
        Path | None, typer.Option("--notes", help="a Markdown file put at the top of the index")
    ] = None,
    recordings: Annotated[int, typer.Option(min=0, help="successful and failed recordings linked per cell")] = 2,
    all_: Annotated[
        bool, typer.Option("--all", help="also trials of configurations the suite last run into DIR did not have")
    ] = False,
) -> None:
    """Tables like the paper's Table III (Markdown + CSV, the paper's numbers beside), PNG plots and an index of
    recordings: REPORT/index.md."""
    from egbench.errors import ConfigError
    from egbench.results.paper import build_report, parse_training

    if notes_file is not None and not notes_file.is_file():
        raise ConfigError(f"--notes {notes_file}: no such file")
    report_dir = out if out is not None else run_dir / "report"
    built = build_report(
        run_dir,
        report_dir,
        training=[parse_training(t) for t in training or []],
        notes_file=notes_file,
        all_=all_,
        per_cell=recordings,
    )
    for path in built.files:
        typer.echo(f"  {path}")
    held = sum(c.held is True for c in built.claims)
    judged = sum(c.held is not None for c in built.claims)
    typer.echo(f"wrote {built.index} ({len(built.cells)} cells; the paper's claims held {held}/{judged})")


@app.command()
def view(
    out: Annotated[Path, typer.Argument(help="output directory of a run")],
    trial: Annotated[str | None, typer.Option(help="one trial: its id or an id prefix")] = None,
    failed: Annotated[bool, typer.Option("--failed", help="only failed trials")] = False,
    failure: Annotated[str | None, typer.Option(help="only trials that failed this way (e.g. slipped)")] = None,
    gripper: Annotated[str | None, typer.Option(help="only this gripper (a shell pattern)")] = None,
    object_name: Annotated[
        str | None, typer.Option("--object", help="only this object: name or set/name (a shell pattern: 'box_*')")
    ] = None,
    simulator: Annotated[str | None, typer.Option(help="only this simulator (a shell pattern)")] = None,
    limit: Annotated[int | None, typer.Option(min=1, help="open at most this many")] = None,
) -> None:
    """Open a run's recordings in the rerun viewer, filtered; print the command where there is no display."""
    import subprocess

    from egbench.results.recording.browse import RecordingFilter, select_recordings
    from egbench.results.store import ResultStore

    store = ResultStore(out, create=False)
    rows = list(store.rows())
    store.close()
    where = RecordingFilter(trial, failed, failure, gripper, object_name, simulator)
    selected = select_recordings(out, rows, where)[:limit]
    for row, _ in selected:
        typer.echo(f"  {row['failure'] or 'success':<22} {row['trial_id']}")
    paths = [str(path) for _, path in selected]
    beside = Path(sys.executable).with_name("rerun")  # the environment's own viewer, even when it is not on PATH
    viewer = str(beside) if beside.is_file() else shutil.which("rerun")
    if viewer and (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or sys.platform == "darwin"):
        subprocess.Popen([viewer, *paths])
        typer.echo(f"opened {len(paths)} recording(s) in rerun ({where.describe()})")
    else:
        typer.echo(f"{len(paths)} recording(s) ({where.describe()}); no display here, open them where there is with:")
        typer.echo("  " + " ".join(["rerun", *paths]))


@app.command()
def plugins() -> None:
    """List installed plugins: name, group, distribution, version and whether it loads."""
    from rich.markup import escape
    from rich.table import Table

    from egbench.registry import GROUPS, Registry

    registry = Registry.default()
    table = Table(title="egbench plugins")
    for col in ("name", "group", "distribution", "version", "status"):
        table.add_column(col)
    for kind in GROUPS:
        for name in registry.names(kind):
            info = registry.info(kind, name)
            status = escape(registry.load_status(kind, name))  # "[learning]" is text, not rich markup
            table.add_row(name, info.group, info.distribution, info.version, status)
    console = _console()
    console.print(table)
    for conflict in registry.conflicts:
        console.print(f"conflict: {conflict}")


gripper_app = typer.Typer(help="Inspect, check and generate grippers.", no_args_is_help=True)
app.add_typer(gripper_app, name="gripper")

app.add_typer(train_app, name="train")
app.add_typer(eval_app, name="eval")
from egbench.cli import pssn as _pssn  # noqa: E402, F401 (registers `train pssn` and `eval pssn`)


@gripper_app.command("list")
def gripper_list() -> None:
    """Registered grippers: fingers, actuators, joints, closed loops and source."""
    from rich.table import Table

    from egbench.hands.folders import resolve_gripper
    from egbench.registry import Registry

    registry = Registry.default()
    table = Table(title="egbench grippers")
    for col in ("name", "fingers", "actuators", "joints", "closed loops", "source", "distribution"):
        table.add_column(col)
    for name in registry.names("grippers"):
        g = resolve_gripper(registry, name)
        table.add_row(
            name,
            str(g.n_fingers),
            str(g.n_actuators),
            str(len(g.movable_joints)),
            str(len(g.spec.closed_loops)),
            g.spec.source,
            registry.info("grippers", name).distribution,
        )
    _console().print(table)


def _gripper(name: str):
    from egbench.hands.folders import gripper_by_name_or_folder

    return gripper_by_name_or_folder(name)


@gripper_app.command("workspace")
def gripper_workspace(
    name: Annotated[str, typer.Argument(help="registered gripper name, or a gripper folder")],
    rows: Annotated[int, typer.Option("--rows", "-L", min=1, help="actuator samples (rows of the workspace)")] = 4096,
    seed: Annotated[int, typer.Option(help="seed of the scrambled Sobol sampling")] = 0,
    backend: Annotated[str, typer.Option(help="'kinematic' or a simulator plugin (runs the model to rest)")] = (
        "kinematic"
    ),
    out: Annotated[Path | None, typer.Option(help="also write the workspace to this .npz")] = None,
) -> None:
    """Sample a gripper's fingertip workspace: (L, N, 3) fingertips in the palm frame plus the actuator values."""
    import time

    import numpy as np

    from egbench.hands.workspace import cache_dir, fingertip_workspace

    gripper = _gripper(name)
    start = time.perf_counter()
    ws = fingertip_workspace(gripper, rows=rows, seed=seed, backend=backend)
    elapsed = time.perf_counter() - start
    extents = ", ".join(f"{e * 1000:.1f}" for e in ws.extents())
    typer.echo(
        f"{gripper.name}: {ws.tips_palm.shape[0]} rows × {gripper.n_fingers} fingertips ({backend}, seed {seed}) "
        f"in {elapsed:.2f} s; extents {extents} mm; S is {ws.flat.shape[0]}×{ws.flat.shape[1]} "
        "(rows × 3·fingers: each row the fingertips' palm-frame xyz one after another)"
    )
    typer.echo(f"cache: {cache_dir()}")
    if out is not None:
        np.savez_compressed(out, tips_palm=ws.tips_palm, actuators=ws.actuators, flat=ws.flat)
        typer.echo(f"wrote {out}")


def _finger_table(g):
    """Fingers in finger order (= contact order), with what moves each and where its pad faces when open."""
    import numpy as np
    from rich.table import Table

    moves = g.actuator_fingers  # (A, N)
    tips = g.fingertips_palm(g.open_actuators[None])[0]
    pads = g.fingertip_normals_palm(g.open_actuators[None])[0]
    table = Table(title="fingers (finger order = contact order)")
    for col in (
        "#",
        "finger",
        "link",
        "tip (link frame, m)",
        "pad normal (link)",
        "tip open (palm, mm)",
        "pad open (palm)",
    ):
        table.add_column(col)
    table.add_column("moved by")
    for i, f in enumerate(g.spec.fingers):
        moved = ", ".join(a.name for a, m in zip(g.spec.actuators, moves[:, i], strict=True) if m) or "-"
        table.add_row(
            str(i),
            f.name,
            f.link,
            np.array2string(np.asarray(f.tip), precision=4, separator=", "),
            np.array2string(np.asarray(f.pad_normal), precision=3, separator=", "),
            np.array2string(tips[i] * 1000, precision=1, separator=", "),
            np.array2string(pads[i], precision=2, separator=", ", suppress_small=True),
            moved,
        )
    return table


def _joint_table(g):
    """Every URDF joint that moves: its type, links, limits and how it is driven (actuated, coupled or passive)."""
    from rich.table import Table

    actuated = {a.joint: a.name for a in g.spec.actuators}
    coupled = {c.joint: f"{c.a:g}·{c.actuator}{c.b:+g}" for c in g.spec.couplings}
    passive = set(g.passive_joints)
    table = Table(title="joints")
    for col in ("joint", "type", "parent → child", "limits", "driven"):
        table.add_column(col)
    for j in g.joints:
        if j.kind == "fixed":
            continue
        if j.name in actuated:
            driven = f"actuator {actuated[j.name]}"
        elif j.name in coupled:
            driven = f"coupled: {coupled[j.name]}"
        elif j.name in passive:
            driven = "passive (closed loop)"
        else:
            driven = "-"
        limits = f"[{j.limits[0]:.3f}, {j.limits[1]:.3f}]" if j.kind != "continuous" else "-"
        table.add_row(j.name, j.kind, f"{j.parent} → {j.child}", limits, driven)
    return table


@gripper_app.command("show")
def gripper_show(
    name: Annotated[str, typer.Argument(help="registered gripper name, or a gripper folder")],
    rrd: Annotated[Path | None, typer.Option(help="write a rerun recording of the workspace sweep here")] = None,
    rows: Annotated[int, typer.Option(min=1, help="workspace rows in the recording")] = 512,
) -> None:
    """Summarise a gripper; optionally record it sweeping its workspace (with the workspace cloud per finger)."""
    from rich.table import Table

    from egbench.hands.workspace import fingertip_workspace

    g = _gripper(name)
    console = _console()
    console.print(
        f"[bold]{g.name}[/bold] — {g.n_fingers} fingers, {g.n_actuators} actuators, {len(g.movable_joints)} joints "
        f"({len(g.passive_joints)} passive), {len(g.spec.closed_loops)} closed loops; {g.spec.source}; "
        f"folder {g.folder}; content hash {g.content_hash}"
    )
    table = Table(title="actuators")
    for col in ("actuator", "joint", "range", "open", "squeeze", "kp", "max force", "preshape", "coupled joints"):
        table.add_column(col)
    for a in g.spec.actuators:
        coupled = ", ".join(f"{c.joint} = {c.a:g}·a{c.b:+g}" for c in g.spec.couplings if c.actuator == a.name)
        table.add_row(
            a.name,
            a.joint,
            f"[{a.range[0]:.3f}, {a.range[1]:.3f}]",
            f"{a.open:g}",
            f"{a.squeeze:g}",
            f"{a.kp:g}",
            f"{a.max_force:g}",
            "yes" if a.preshape else "",
            coupled or "-",
        )
    console.print(table)
    console.print(_finger_table(g))
    console.print(_joint_table(g))
    ws = fingertip_workspace(g, rows=rows)
    extents = ", ".join(f"{e * 1000:.1f}" for e in ws.extents())
    console.print(f"fingertip workspace ({len(ws.tips_palm)} rows): extents {extents} mm in the palm frame")
    if rrd is not None:
        from egbench.results.recorder import write_gripper_sweep
        from egbench.results.recording.draw import finger_legend

        write_gripper_sweep(rrd, g, ws)
        fingers = finger_legend([f.name for f in g.spec.fingers])
        console.print(f"recording: {rrd}  (open it with: rerun {rrd}); fingers: {fingers}")


@app.command("new")
def new(
    kind: Annotated[str, typer.Argument(help="generator, ik-solver, simulator or gripper")],
    name: Annotated[str, typer.Argument(help="the plugin's name (^[a-z][a-z0-9_]*$), as suites will use it")],
    out: Annotated[Path, typer.Option("--out", "-o", help="folder to write egbench-<name>/ into")] = Path("."),
) -> None:
    """Write a working, installable plugin distribution to start from, with its conformance test and a suite."""
    from egbench.scaffold import write_skeleton

    root = write_skeleton(kind, name, out)
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        typer.echo(f"  {path}")
    typer.echo(f"wrote {root}; next: pip install -e {root} && pytest {root / 'tests'}")


export_app = typer.Typer(
    help="Export what a suite's trials see, for working on a plugin offline.", no_args_is_help=True
)
app.add_typer(export_app, name="export")


@export_app.command("clouds")
def export_clouds_command(
    suite: Annotated[Path, typer.Argument(help="suite YAML file")],
    out: Annotated[Path, typer.Option("--out", "-o", help="directory to write the clouds and index.json into")],
    limit: Annotated[int | None, typer.Option(min=1, help="write at most this many clouds")] = None,
) -> None:
    """Write the observed cloud and object pose of each trial of a suite (one per simulator × gripper × object ×
    trial index: generators and IK solvers see the same one); egbench.testing.load_clouds reads them."""
    from egbench.config.suite import load_suite
    from egbench.results.export import export_clouds

    entries = export_clouds(
        load_suite(suite), out, limit=limit, on_cloud=lambda name, n: typer.echo(f"  {name}: {n} points")
    )
    trials = sum(len(e["trial_ids"]) for e in entries)
    typer.echo(f"wrote {len(entries)} clouds (seen by {trials} trials) and index.json to {out}")


from egbench.cli.data import data_app  # noqa: E402  (a sub-app; it imports nothing heavy)
from egbench.cli.gripper_gen import register as _register_gripper_commands  # noqa: E402

_register_gripper_commands(gripper_app)

app.add_typer(data_app, name="data")


def main() -> None:
    try:
        app()
    except EgbenchError as exc:
        if os.environ.get("EGBENCH_DEBUG"):
            raise
        print(f"egbench: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    except OSError as exc:  # an output path that cannot be written, a full disk
        if os.environ.get("EGBENCH_DEBUG"):
            raise
        print(f"egbench: error: {exc}", file=sys.stderr)
        sys.exit(1)
    except MemoryError:
        if os.environ.get("EGBENCH_DEBUG"):
            raise
        print("egbench: error: out of memory (a suite or file far larger than it looks?)", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
