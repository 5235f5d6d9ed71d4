"""``egbench data``: generate ground-truth contact sets, summarise them, and check them by execution."""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Annotated

import typer

from egbench.errors import ConfigError

data_app = typer.Typer(help="Ground-truth contact-set datasets: generate, stats, validate.", no_args_is_help=True)


def _spec_from_options(grippers: list[str], objects: list[str], views: int, seed: int):
    """A one-split spec from the command line: objects as SET or SET:GLOB (e.g. primitives, pybullet_data:duck)."""
    from egbench.dataset.spec import spec_from_data

    object_sets = []
    for item in objects:
        name, _, pattern = item.partition(":")
        object_sets.append({"name": name, **({"include": [pattern]} if pattern else {})})
    data = {"name": "cli", "seed": seed, "grippers": grippers, "splits": {"train": {"object_sets": object_sets}}}
    data["splits"]["train"]["views"] = views
    return spec_from_data(data, "command line")


@data_app.command("generate")
def generate(
    out: Annotated[Path, typer.Option("--out", "-o", help="dataset directory (resumes what is there)")],
    spec: Annotated[Path | None, typer.Option(help="dataset spec YAML (data/specs/small.yaml)")] = None,
    grippers: Annotated[list[str] | None, typer.Option("--grippers", help="without --spec: gripper names")] = None,
    objects: Annotated[
        list[str] | None, typer.Option("--objects", help="without --spec: object sets, SET or SET:GLOB")
    ] = None,
    views: Annotated[int, typer.Option(min=1, help="without --spec: views per object")] = 1,
    workers: Annotated[int | None, typer.Option(min=1, help="worker processes (default: the spec's)")] = None,
    seed: Annotated[int | None, typer.Option(help="override the spec's seed")] = None,
) -> None:
    """Render every (gripper, object, view) as a trial observes it and store its labelled contact sets."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from egbench.backend.logs import logs_in
    from egbench.cli import _console
    from egbench.dataset.generate import generate as run_generate
    from egbench.dataset.spec import load_spec, spec_from_data, spec_json
    from egbench.results.runner import sigterm_interrupts

    if spec is not None:
        if grippers or objects:
            raise ConfigError("data generate: give --spec or --grippers/--objects, not both")
        loaded = load_spec(spec)
        if seed is not None:
            loaded = spec_from_data({**spec_json(loaded), "seed": seed}, loaded.source, loaded.positions)
    else:
        if not grippers or not objects:
            raise ConfigError("data generate: give --spec FILE, or --grippers and --objects")
        loaded = _spec_from_options(grippers, objects, views, seed or 0)
    console = _console()
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("positives {task.fields[positives]}"),
        TimeRemainingColumn(),
        console=console,
    )
    state = {"task": None, "positives": 0}

    def on_start(total: int, skipped: int) -> None:
        console.print(f"{loaded.spec.name}: {total} views, {skipped} already in {out}")
        state["task"] = progress.add_task(loaded.spec.name, total=total - skipped, positives=0)

    def on_view(entry) -> None:
        state["positives"] += entry["counts"].get("positives", 0)
        progress.update(state["task"], advance=1, positives=state["positives"])

    with sigterm_interrupts() as termination, progress, logs_in(out):
        summary = run_generate(loaded, out, workers=workers, on_start=on_start, on_view=on_view)
    console.print(
        f"generated {summary.generated} views in {summary.seconds:.1f} s, skipped {summary.skipped}; {out}/index.jsonl"
    )
    if summary.interrupted:
        how = "SIGTERM" if termination.received else "Ctrl-C"
        console.print(f"interrupted ({how}): finished shards are kept; run the same command again to resume")
        raise typer.Exit(128 + (signal.SIGTERM if termination.received else signal.SIGINT))


@data_app.command("stats")
def stats(
    directory: Annotated[Path, typer.Argument(help="dataset directory")],
    plots: Annotated[Path | None, typer.Option(help="where the PNGs go (default: DIR/stats)")] = None,
) -> None:
    """Samples per gripper and object, positives per stage, reachable share, GQS/ε histograms, the μ sweep."""
    from egbench.cli import _console
    from egbench.dataset.stats import dataset_stats, render_stats, write_plots

    summary = dataset_stats(directory)
    console = _console()
    for table in render_stats(summary):
        console.print(table)
    for path in write_plots(summary, plots or directory / "stats"):
        console.print(f"plot: {path}")


@data_app.command("validate")
def validate(
    directory: Annotated[Path, typer.Argument(help="dataset directory")],
    samples: Annotated[int, typer.Option(min=1, help="stored sets of each kind executed per gripper")] = 8,
    gripper: Annotated[list[str] | None, typer.Option(help="only these grippers")] = None,
    out: Annotated[
        Path | None, typer.Option(help="run directory (default: DIR/validation, DIR/validation-sac)")
    ] = None,
    workers: Annotated[int, typer.Option(min=1)] = 1,
    ik: Annotated[str, typer.Option(help="IK solver that takes planner settings: analytic or sac")] = "analytic",
    ik_only: Annotated[
        bool,
        typer.Option(
            "--ik-only",
            help="execute the solver's own solutions only, not the labels' workspace rows (rigid_candidates off): "
            "compares IK solvers",
        ),
    ] = False,
) -> None:
    """Execute stored positives and negatives in the dataset's simulator through the trial protocol (replayed by
    the ``dataset`` contact generator, analytic IK unless --ik says sac) and compare how often each lifts the
    object."""
    from egbench.cli import _console
    from egbench.dataset.validate import render_validation, run_validation

    name = "validation" + ("" if ik == "analytic" else f"-{ik}") + ("-ik-only" if ik_only else "")
    rates = run_validation(directory, samples, out or directory / name, gripper, workers, ik, ik_only)
    _console().print(render_validation(rates))
