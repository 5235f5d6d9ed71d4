"""``egbench gripper generate`` and ``egbench gripper validate``: procedural grippers and a check for any folder."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from egbench.errors import EgbenchError

SIM_TOLERANCE_MM = 5.0  # a simulated fingertip further than this from the kinematic model's fails validation


def register(gripper_app: typer.Typer) -> None:
    gripper_app.command("generate")(generate)
    gripper_app.command("validate")(validate)


def generate(
    seed: Annotated[int, typer.Option(min=0, help="the seed; the same seed writes the same bytes")],
    out: Annotated[Path, typer.Option("--out", "-o", help="gripper folder to write (created; must be empty)")],
    fingers: Annotated[
        int | None, typer.Option(help="finger count (default: drawn, 2–5; 2–3 with --closed-loop)")
    ] = None,
    closed_loop: Annotated[bool, typer.Option("--closed-loop", help="a five-bar closed-loop palm (RUTH-like)")] = False,
    force: Annotated[bool, typer.Option(help="replace the files of a non-empty --out folder")] = False,
) -> None:
    """Write a procedurally generated gripper folder (URDF + gripper.yaml, boxes only): random finger count, link
    lengths, joint ranges and palm layout, optionally a closed-loop palm."""
    from egbench.hands.gripper import Gripper
    from egbench.hands.procedural import generate_gripper, write_gripper

    folder = write_gripper(generate_gripper(seed, fingers, closed_loop), out, force)
    g = Gripper.load(folder)
    typer.echo(
        f"{g.name}: {g.n_fingers} fingers, {g.n_actuators} actuators, {len(g.movable_joints)} joints, "
        f"{len(g.spec.closed_loops)} closed loops; wrote {folder} (content hash {g.content_hash})"
    )


def validate(
    folder: Annotated[str, typer.Argument(help="gripper folder, or a registered gripper name")],
    simulators: Annotated[
        list[str] | None, typer.Option("--simulator", "-s", help="also run it to rest in this simulator (repeat)")
    ] = None,
    rows: Annotated[int, typer.Option(min=1, help="kinematic workspace rows")] = 512,
    sim_rows: Annotated[int, typer.Option(min=1, help="workspace rows run in each simulator")] = 6,
) -> None:
    """Open a gripper folder (schema and URDF checks), sample its workspace and, with --simulator, compare the
    simulated fingertips at rest with the kinematic model's; exit 1 if any is more than 5 mm off."""
    import numpy as np

    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench.hands.workspace import fingertip_workspace, simulate_fingertips

    g = gripper_by_name_or_folder(folder)
    ws = fingertip_workspace(g, rows=rows)
    if len(ws.tips_palm) == 0:
        raise EgbenchError(f"{g.name}: no workspace row closes its loops")
    extents = ", ".join(f"{e * 1000:.1f}" for e in ws.extents())
    typer.echo(f"{g.name}: ok; {len(ws.tips_palm)} of {rows} workspace rows, extents {extents} mm")
    bad = []
    pick = np.linspace(0, len(ws.actuators) - 1, min(sim_rows, len(ws.actuators))).astype(int)
    for name in simulators or []:
        tips = simulate_fingertips(g, ws.actuators[pick], name)
        off = np.linalg.norm(tips - ws.tips_palm[pick], axis=2) * 1000
        typer.echo(f"  {name}: fingertips at rest {off.max():.2f} mm from the model at most ({len(pick)} rows)")
        if not np.isfinite(off).all() or off.max() > SIM_TOLERANCE_MM:
            bad.append(name)
    if bad:
        typer.echo(f"{g.name}: simulated fingertips disagree with the model in {', '.join(bad)}", err=True)
        raise typer.Exit(1)
