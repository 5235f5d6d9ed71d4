"""``egbench train pssn`` and ``egbench eval pssn``: the EfficientGrasp networks (plugin ``egbench_efficientgrasp``),
trained from an ``egbench data generate`` directory and measured as the paper's Table II."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from egbench.cli.ik import eval_app, train_app


@train_app.command("pssn")
def train_pssn(
    data: Annotated[Path, typer.Option(help="dataset directory (egbench data generate)")],
    out: Annotated[Path, typer.Option(help="run folder: progress.csv, checkpoint.pt, model.pt")],
    config: Annotated[str, typer.Option(help="network sizes: small (CPU) or paper")] = "small",
    feature: Annotated[
        str,
        typer.Option(
            help="gripper feature: efficientgrasp (fingertip workspace), unigrasp (link clouds at the 2^D + 1 "
            "operation modes) or unigrasp-insufficient (3 of them); the PSSN and its training are the same"
        ),
    ] = "efficientgrasp",
    device: Annotated[str, typer.Option(help="cpu or cuda")] = "cpu",
    resume: Annotated[bool, typer.Option("--resume", help="continue the run in --out from its checkpoint")] = False,
    seed: Annotated[int, typer.Option(help="seed of weights, batches and augmentation")] = 0,
    ae_epochs: Annotated[int, typer.Option(min=0, help="autoencoder epochs (50 steps each)")] = 20,
    epochs: Annotated[
        tuple[int, int, int], typer.Option(help="epochs of stage 1, 2 and 3 (trained one after another)")
    ] = (30, 30, 30),
    batch_size: Annotated[int, typer.Option(min=1)] = 8,
    k: Annotated[
        tuple[int, int, int] | None, typer.Option(help="k1 k2 k3: points, pairs and sets kept (default: the config's)")
    ] = None,
    exclude: Annotated[
        list[str] | None, typer.Option(help="leave this gripper out of the autoencoder and the PSSN")
    ] = None,
    ae_gripper: Annotated[
        list[str] | None,
        typer.Option(help="also train the autoencoder (only) on this gripper folder or name, e.g. a generated one"),
    ] = None,
    max_epochs: Annotated[
        int | None, typer.Option(min=1, help="stop after this many epochs of this call (--resume continues)")
    ] = None,
    threads: Annotated[int, typer.Option(min=1, help="torch threads")] = 1,
    rrd: Annotated[Path | None, typer.Option(help="also write the curves as rerun scalars to this .rrd")] = None,
    schedule: Annotated[
        str,
        typer.Option(
            help="sequential (each stage with the earlier ones frozen, the paper's) or joint (stage 1's epochs train "
            "every stage's loss together, the backbone included; stage 2/3 epochs then fine-tune the heads)"
        ),
    ] = "sequential",
    forcing: Annotated[
        str,
        typer.Option(
            help="stage 2/3 candidate pools: none (as at inference), mixed (a ground-truth set forced in beside as "
            "many random points) or members (the ground truth forced in alone: leaks, see docs/efficientgrasp.md)"
        ),
    ] = "mixed",
    eval_every: Annotated[int, typer.Option(min=1, help="test-split Top-k every this many epochs")] = 1,
    init: Annotated[Path | None, typer.Option(help="start from this model.pt's weights")] = None,
    start: Annotated[str, typer.Option(help="first phase trained: ae, stage1, stage2 or stage3 (with --init)")] = "ae",
    fraction: Annotated[
        float, typer.Option(min=0.0, max=1.0, help="train on this share of the training objects (seeded subset)")
    ] = 1.0,
    stage_loss: Annotated[
        str,
        typer.Option(
            help="stage 2/3 loss: listnet (softmax over every candidate) or bce (balanced binary cross-entropy "
            "with the head's highest-scored wrong sets as hard negatives)"
        ),
    ] = "listnet",
    set_geometry: Annotated[
        bool,
        typer.Option(
            "--set-geometry/--no-set-geometry",
            help="the pair/triple heads also see each set's normal geometry (with --init: those heads start fresh)",
        ),
    ] = False,
    set_prior: Annotated[
        bool,
        typer.Option(
            "--set-prior/--no-set-prior",
            help="the pair/triple heads' logits start from an antipodality score (a learned scale), the MLP adding "
            "to it (with --init: those heads start fresh)",
        ),
    ] = False,
) -> None:
    """Train the gripper autoencoder, then PSSN stages 1, 2 and 3 one after another (earlier ones frozen).
    With --resume the run's own settings are used (the checkpoint's), whatever the other options say."""
    import torch
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from egbench.cli import _console
    from egbench.errors import ConfigError
    from egbench_efficientgrasp.networks import GRIPPER_FEATURES
    from egbench_efficientgrasp.training import PHASES, TrainConfig, train

    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda: torch sees no CUDA device here")
    if feature not in GRIPPER_FEATURES:
        raise ConfigError(f"--feature {feature}: one of {', '.join(GRIPPER_FEATURES)}")
    torch.set_num_threads(threads)
    train_config = TrainConfig(
        config=config,
        feature=feature,
        seed=seed,
        ae_epochs=ae_epochs,
        stage_epochs=tuple(epochs),
        batch_size=batch_size,
        exclude=tuple(exclude or ()),
        ae_grippers=tuple(str(Path(g).resolve()) if Path(g).is_dir() else g for g in ae_gripper or ()),
        k=tuple(k) if k else None,
        schedule=schedule,
        fraction=fraction,
        forcing=forcing,
        init=str(init.resolve()) if init else None,
        start=start,
        eval_every=eval_every,
        stage_loss=stage_loss,
        set_geometry=set_geometry,
        set_prior=set_prior,
    )
    console = _console()
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("loss {task.fields[loss]}  test top-1 {task.fields[top1]}"),
        TimeRemainingColumn(),
        console=console,
    )
    with progress:
        tasks = {p: progress.add_task(p, total=train_config.epochs(p), loss="-", top1="-", start=False) for p in PHASES}

        def on_epoch(row: dict) -> None:
            task = tasks[row["phase"]]
            progress.start_task(task)
            top1 = f"{100 * float(row['test_top1']):.1f} %" if row["test_top1"] != "" else "-"
            progress.update(task, completed=row["epoch"], loss=f"{row['loss']:.4f}", top1=top1)

        model = train(
            data, out, train_config, resume=resume, device=device, on_epoch=on_epoch, rrd=rrd, max_epochs=max_epochs
        )
    console.print(f"model: {model}  (evaluate: egbench eval pssn --data {data} --checkpoint {model})")


@eval_app.command("pssn")
def eval_pssn(
    data: Annotated[Path, typer.Option(help="dataset directory (egbench data generate)")],
    checkpoint: Annotated[
        Path | None, typer.Option(help="model.pt or checkpoint.pt (default: the shipped model)")
    ] = None,
    split: Annotated[str, typer.Option(help="dataset split")] = "test",
    gripper: Annotated[list[str] | None, typer.Option(help="only these grippers")] = None,
    device: Annotated[str, typer.Option(help="cpu or cuda")] = "cpu",
    cloud: Annotated[
        str,
        typer.Option(
            help="network input: 'label' (the labelled whole-surface cloud, as trained) or 'observed' (what a trial "
            "gives the generator; sets matched by position)"
        ),
    ] = "label",
    complete: Annotated[
        str, typer.Option(help="with --cloud observed: none or mirror (the generator's option; its default is mirror)")
    ] = "none",
    markdown: Annotated[bool, typer.Option("--markdown", help="print the table as Markdown")] = False,
    threads: Annotated[int, typer.Option(min=1, help="torch threads")] = 1,
    k: Annotated[
        tuple[int, int, int] | None,
        typer.Option(help="k1 k2 k3 at inference, with --cloud label (default: the model's)"),
    ] = None,
    modes: Annotated[
        str | None,
        typer.Option(
            help="a UniGrasp model only: 'insufficient' computes its gripper feature from 3 operation modes "
            "instead of all 2^D + 1 (with --cloud label)"
        ),
    ] = None,
    spannable: Annotated[
        bool,
        typer.Option(
            "--spannable",
            help="with --cloud label: never propose a set whose contacts are closer than the dataset's "
            "min_separation or farther apart than the gripper's fingertips reach (the labeller's candidate rule)",
        ),
    ] = False,
) -> None:
    """Top-1 and Top-10 accuracy within 5 mm per stage and per gripper (the paper's Table II)."""
    import torch

    from egbench.cli import _console
    from egbench.errors import ConfigError
    from egbench_efficientgrasp.evaluate import evaluate, evaluate_observed, render, to_markdown
    from egbench_efficientgrasp.generator import shipped_model_path

    torch.set_num_threads(threads)
    model = checkpoint or shipped_model_path()
    if modes not in (None, "all", "insufficient"):
        raise ConfigError(f"--modes {modes}: all or insufficient")
    if cloud == "label":
        rows = evaluate(model, data, split, gripper, device, modes, tuple(k) if k else None, spannable)
    elif cloud == "observed":
        if complete not in ("none", "mirror"):
            raise ConfigError(f"--complete {complete}: none or mirror")
        rows = evaluate_observed(model, data, split, complete, gripper)
    else:
        raise ConfigError(f"--cloud {cloud}: label or observed")
    if markdown:
        typer.echo(to_markdown(rows))
    else:
        _console().print(render(rows))
