"""Training the workspace autoencoder and the PSSN from an egbench dataset, resumably.

Phases, in order (the paper's schedule: each stage trained with the earlier ones frozen):

1. ``ae``: the gripper autoencoder on every gripper of the dataset: EfficientGrasp's workspace autoencoder
   (random row subsets each step, coupled Chamfer loss) or, with ``feature`` ``unigrasp``/``unigrasp-insufficient``,
   UniGrasp's link-cloud autoencoder (``egbench_unigrasp.feature``: random operation modes and points, Chamfer).
   Its encoder is then frozen and each gripper's feature computed once (256-d, or UniGrasp's 768-d). Grippers the
   encoder cannot represent (UniGrasp: closed loops) are left out of every phase, their views too.
2. ``stage1``: backbone, fusion and point head on the training views (rotated about the vertical axis at random,
   a valid augmentation: the labels are about the object and the table); ListNet loss over every point, the
   targets being the points within 5 mm of a point of a positive set.
3. ``stage2``: the pair head on pairs of the k₁ best points (the backbone frozen, its features computed once per
   view); ``forcing`` (``set_batch``) decides whether a ground-truth set is put into the pool: ``mixed`` (default)
   beside as many random points, ``members`` alone (leaks: the heads learn to spot the forced points), ``none``.
4. ``stage3``: the triple head on the k₂ best pairs (stage 2 frozen) extended by each pool point, likewise.

``schedule="joint"`` trains every stage's loss in stage 1's epochs instead (backbone included).

``progress.csv`` gets one row per epoch (phase, loss, the held-out Top-1/Top-10 of the phase's stage on the test
split); ``checkpoint.pt`` (after every epoch) holds everything a resume needs and loads with ``weights_only=True``;
``model.pt`` is the shippable network (no decoder, no optimiser).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from egbench.errors import ConfigError, UnsupportedGripperError
from egbench.runlog import ProgressLog, run_folder
from egbench_efficientgrasp.data import Sample, dataset_grippers, gripper_folders, load_samples

CHECKPOINT = "checkpoint.pt"
MODEL = "model.pt"
PROGRESS = "progress.csv"
FORMAT = "egbench-efficientgrasp-1"
PHASES = ("ae", "stage1", "stage2", "stage3")
PROGRESS_FIELDS = ["phase", "epoch", "steps", "loss", "test_top1", "test_top10", "wall_s"]


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    config: str = "small"  # network sizes: NetConfig.named
    feature: str = "efficientgrasp"  # the gripper feature (networks.GRIPPER_FEATURES): the one thing that differs
    seed: int = 0
    ae_epochs: int = 20  # of ``ae_steps_per_epoch`` steps
    ae_steps_per_epoch: int = 50
    ae_rows: int = 512  # rows of each workspace (points of each cloud) per step
    ae_clouds: int = 4  # unigrasp: operation modes of each gripper per step
    stage_epochs: tuple[int, int, int] = (30, 30, 30)
    batch_size: int = 8
    lr: float = 2e-3  # the paper's Adam learning rate
    ae_lr: float = 1e-3
    rotate: bool = True
    exclude: tuple[str, ...] = ()  # grippers left out of the autoencoder and the PSSN
    k: tuple[int, int, int] | None = None  # k₁, k₂, k₃ (default: the network config's)
    ae_grippers: tuple[str, ...] = ()  # more gripper folders (or names) for the autoencoder only, not the PSSN
    schedule: str = "sequential"  # "joint": stage 1's phase trains every stage together (backbone included)
    fraction: float = 1.0  # share of the training objects used (a seeded subset, every view of each; data curve)
    forcing: str = "mixed"  # stage 2/3 pools: set_batch's FORCING (the original code's teacher forcing: "members")
    init: str | None = None  # start from this model.pt's weights (autoencoder, backbone, heads)
    start: str = "ae"  # the first phase trained (e.g. "stage2" with ``init``: only the later heads)
    eval_every: int = 1  # the test split's Top-k every this many epochs of a phase (and after its last)
    stage_loss: str = "listnet"  # stage 2/3 loss: networks.SET_LOSSES (listnet, or bce with hard negatives)
    set_geometry: bool = False  # the pair/triple heads also see each set's normal geometry (NetConfig.set_geometry)
    set_prior: bool = False  # the pair/triple heads start from an antipodality score (NetConfig.set_prior)

    def net(self):
        from egbench_efficientgrasp.networks import NetConfig

        net = dataclasses.replace(
            NetConfig.named(self.config), feature=self.feature, set_geometry=self.set_geometry, set_prior=self.set_prior
        )
        if self.k is not None:
            net = dataclasses.replace(net, k1=self.k[0], k2=self.k[1], k3=self.k[2])
        return net

    def epochs(self, phase: str) -> int:
        return self.ae_epochs if phase == "ae" else self.stage_epochs[PHASES.index(phase) - 1]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> TrainConfig:
        data = dict(data)
        for key in ("stage_epochs", "exclude", "k", "ae_grippers"):
            if data.get(key) is not None:
                data[key] = tuple(data[key])
        return TrainConfig(**data)


# --- batches -------------------------------------------------------------------------------------------------------


def rotate_z(points: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], np.float32)
    return points @ R.T


def pad_truth(truths: list[np.ndarray], size: int, device) -> tuple[Any, Any]:
    """Per-sample (G_b, size) index sets → (B, G, size) long and (B, G) mask."""
    import torch

    G = max(1, max(len(t) for t in truths))
    out = torch.zeros(len(truths), G, size, dtype=torch.long)
    mask = torch.zeros(len(truths), G, dtype=torch.bool)
    for b, t in enumerate(truths):
        if len(t):
            out[b, : len(t)] = torch.as_tensor(t)
            mask[b, : len(t)] = True
    return out.to(device), mask.to(device)


class Views:
    """Samples as tensors, their sampling/grouping plans (computed once: rigid-motion invariant) and targets."""

    def __init__(self, samples: list[Sample], model, device):
        import torch

        self.samples = samples
        self.device = device
        self.xyz = [torch.as_tensor(s.xyz) for s in samples]
        self.normals = [torch.as_tensor(s.normals) for s in samples]
        self.plans: list[list] = []
        for xyz in self.xyz:
            self.plans.append([p[0] for p in model.backbone.plan(xyz[None].to(device))])

    def batch(self, indices, rng: np.random.Generator | None = None):
        """(xyz, normals, plan) of these samples, rotated about z at random when ``rng`` is given."""
        import torch

        xyz, normals = [], []
        for i in indices:
            p, n = self.samples[i].xyz, self.samples[i].normals
            if rng is not None:
                angle = rng.uniform(0, 2 * np.pi)
                p, n = rotate_z(p, angle), rotate_z(n, angle)
            xyz.append(torch.as_tensor(p))
            normals.append(torch.as_tensor(n))
        plan = [torch.stack([self.plans[i][j] for i in indices]) for j in range(len(self.plans[0]))]
        return torch.stack(xyz).to(self.device), torch.stack(normals).to(self.device), plan

    def truth(self, indices, stage: int):
        return pad_truth([self.samples[i].truth[stage - 1] for i in indices], stage, self.device)


def point_targets(xyz, truth, mask):
    """(B, M) 1 for points within 5 mm of a point of a positive set."""
    from egbench_efficientgrasp.networks import near_truth

    return (near_truth(xyz, truth) & mask[:, None, :, None]).flatten(2).any(-1).float()


def force_members(pool, members):
    """Put each row's ``members`` (B, s) into its ``pool`` (B, P) (replacing the last entries) where missing."""
    pool = pool.clone()
    for b in range(members.shape[0]):
        slot = pool.shape[1] - 1
        for m in members[b].tolist():
            if not (pool[b] == m).any():
                pool[b, slot] = m
                slot -= 1
    return pool


def stage_batch(model, views: Views, cache, indices, stage: int, rng: np.random.Generator, forcing: str = "mixed"):
    """Candidates, their targets and the model's logits for one batch of stage 2 or 3 (features cached)."""
    import torch

    xyz, normals, _ = views.batch(indices)
    h = torch.stack([cache["h"][i] for i in indices])
    logits = torch.stack([cache["logits"][i] for i in indices])
    g = torch.stack([cache["g"][views.samples[i].gripper] for i in indices])
    truth, mask = views.truth(indices, stage)
    return set_batch(model, xyz, normals, h, logits, g, truth, mask, stage, rng, forcing)


FORCING = ("none", "mixed", "members")


def set_batch(
    model, xyz, normals, h, logits, g, truth, mask, stage: int, rng: np.random.Generator, forcing: str = "mixed"
):
    """Stage 2 or 3 candidates from the stage-1 ``logits``' top k₁, their targets and logits, and the candidates'
    validity mask (None for stage 2).

    ``forcing``: ``none`` trains on the pool as inference builds it (a view whose pool holds no positive adds no
    loss); ``members`` puts a ground-truth set's points into the pool where stage 1 missed them (teacher forcing),
    which leaks: those are exactly the pool's points stage 1 scored low, a cue the head learns instead of the
    geometry, so it ranks positives first only when they are forced in (measured: docs/efficientgrasp.md);
    ``mixed`` forces them in together with as many random points of the cloud, so a low stage-1 score says
    nothing."""
    import torch

    from egbench_efficientgrasp.networks import extend, match_sets, pair_grid

    c = model.config
    chosen = torch.as_tensor([rng.integers(max(1, int(m.sum()))) for m in mask], device=truth.device)
    forced = truth[torch.arange(len(truth)), chosen]  # (B, stage) one ground-truth set per view
    M = xyz.shape[1]
    pool = logits.detach().topk(min(c.k1, M), dim=1).indices
    if forcing == "mixed":
        distractors = torch.as_tensor(rng.integers(M, size=forced.shape), device=forced.device)
        pool = force_members(pool, torch.cat([forced, distractors], dim=1))
    elif forcing == "members":
        pool = force_members(pool, forced)
    pairs = pool[:, pair_grid(pool.shape[1], xyz.device)]
    if stage == 2:
        candidates, valid = pairs, None
        out = model.score_sets(2, h, xyz, normals, g, pairs)
    else:
        with torch.no_grad():
            s2 = model.score_sets(2, h, xyz, normals, g, pairs)
        keep = s2.topk(min(c.k2, s2.shape[1]), dim=1).indices
        kept = pairs.gather(1, keep.unsqueeze(-1).expand(-1, -1, 2))
        if forcing != "none":
            forced_pair = forced[:, :2].sort(dim=1).values
            has = (kept.sort(dim=-1).values == forced_pair[:, None, :]).all(-1).any(-1)
            slot = -2 if forcing == "mixed" else -1
            kept[~has, -1] = forced_pair[~has]
            if forcing == "mixed":  # and a random pair of pool points beside it
                index = torch.as_tensor(rng.integers(pool.shape[1], size=(len(pool), 2)), device=pool.device)
                kept[~has, slot] = pool.gather(1, index)[~has]
        candidates, valid = extend(kept, pool, M)
        out = model.score_sets(3, h, xyz, normals, g, candidates)
    target = (match_sets(xyz, candidates, truth, mask) & mask.any(-1, keepdim=True)).float()
    return out, target, valid


# --- evaluation ----------------------------------------------------------------------------------------------------


def stage_step(
    model,
    views: Views,
    features: dict,
    cache,
    chunk: list[int],
    stage: int,
    rng,
    optimiser,
    rotation_rng,
    joint: bool = False,
    forcing: str = "mixed",
    stage_loss: str = "listnet",
):
    """One optimiser step of a PSSN stage on the views ``chunk`` (stage 1: rotated by ``rotation_rng`` when given;
    ``joint``: stage 1 with the stage 2 and 3 losses added); returns the loss (stage 1 ListNet, stages 2/3
    ``stage_loss``). The training loop and the Table I benchmark take the same step."""
    import torch

    from egbench_efficientgrasp.networks import listnet_loss, set_loss

    if stage == 1:
        xyz, normals, plan = views.batch(chunk, rotation_rng)
        g = torch.stack([features[views.samples[i].gripper] for i in chunk])
        h, logits = model.features(xyz, normals, g, plan)
        truth, mask = views.truth(chunk, 1)
        loss = listnet_loss(logits, point_targets(xyz, truth, mask))
        if joint:  # every stage's loss on the same forward pass, the backbone learning from all of them
            for later in (2, 3):
                rows = [b for b, i in enumerate(chunk) if len(views.samples[i].truth) >= later]
                if not rows:
                    continue
                truth, mask = views.truth([chunk[b] for b in rows], later)
                out, target, valid = set_batch(
                    model, xyz[rows], normals[rows], h[rows], logits[rows], g[rows], truth, mask, later, rng, forcing
                )
                loss = loss + set_loss(stage_loss, out, target, valid)
    else:
        logits, target, valid = stage_batch(model, views, cache, chunk, stage, rng, forcing)
        loss = set_loss(stage_loss, logits, target, valid)
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()
    return loss.detach().item()


def stage_hits(
    model,
    views: Views,
    features: dict,
    indices_by_n: dict[int, list[int]],
    batch_size: int,
    upto: int = 3,
    ceilings: dict | None = None,
    k: tuple[int, int, int] | None = None,
    spans: dict | None = None,
):
    """Per sample: per stage (1-based, up to ``upto``) (top-1 hit, top-10 hit) of the full pipeline, as at
    inference (no teacher forcing). ``ceilings`` (a dict) gets per sample and stage 2/3 whether the stage's
    candidates (the pairs of stage 1's pool; the kept pairs extended by the pool) held a right set at all: the
    most that stage can reach, whatever its head. ``k``: k₁, k₂, k₃ (default: the model's). ``spans``: gripper →
    (min, max) distance of two contacts; sets outside it are never proposed (``PSSN.propose``'s ``span``)."""
    import torch

    from egbench_efficientgrasp.networks import extend, match_sets, pair_grid, within_span

    out: dict[int, dict[int, tuple[bool, bool]]] = {}
    model.eval()
    with torch.no_grad():
        for n, indices in indices_by_n.items():
            for start in range(0, len(indices), batch_size):
                chunk = indices[start : start + batch_size]
                xyz, normals, plan = views.batch(chunk)
                g = torch.stack([features[views.samples[i].gripper] for i in chunk])
                last = min(n, 3, upto)
                span = None
                if spans is not None:
                    span = torch.tensor([spans[views.samples[i].gripper] for i in chunk], device=xyz.device)
                proposal = model.propose(xyz, normals, g, last, plan, k=k, span=span)
                for stage in range(1, last + 1):
                    truth, mask = views.truth(chunk, stage)
                    hit = match_sets(xyz, proposal.sets[stage - 1][:, :10], truth, mask)
                    for b, i in enumerate(chunk):
                        out.setdefault(i, {})[stage] = (bool(hit[b, 0]), bool(hit[b].any()))
                    if ceilings is not None and stage >= 2:
                        pool = proposal.sets[0][..., 0]
                        if stage == 2:
                            candidates, valid = pool[:, pair_grid(pool.shape[1], pool.device)], None
                        else:
                            candidates, valid = extend(proposal.sets[1], pool, xyz.shape[1])
                        if span is not None:
                            inside = within_span(xyz, candidates, span)
                            valid = inside if valid is None else valid & inside
                        held = match_sets(xyz, candidates, truth, mask)
                        held = held if valid is None else held & valid
                        for b, i in enumerate(chunk):
                            ceilings.setdefault(i, {})[stage] = bool(held[b].any())
    return out


def group_by_fingers(samples: list[Sample], indices=None) -> dict[int, list[int]]:
    groups: dict[int, list[int]] = {}
    for i in indices if indices is not None else range(len(samples)):
        groups.setdefault(samples[i].n_fingers, []).append(i)
    return groups


# --- checkpoints ---------------------------------------------------------------------------------------------------


def save_atomic(payload: dict, path: Path) -> None:
    import torch

    tmp = path.with_suffix(".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def model_payload(model, metadata: dict) -> dict:
    """The shippable network: config, weights without the decoder, metadata (JSON-able)."""
    state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items() if not k.startswith("autoencoder.dec")}
    return {"format": FORMAT, "net_config": model.config.to_dict(), "state": state, "metadata": metadata}


def load_model(path: Path, device: str = "cpu"):
    """(PSSN in eval mode, metadata) from a ``model.pt`` or a training ``checkpoint.pt`` (weights_only=True)."""
    import torch

    from egbench_efficientgrasp.networks import PSSN, NetConfig

    path = Path(path)
    if not path.is_file():
        raise ConfigError(
            f"no EfficientGrasp model at {path}; train one with `egbench train pssn --data DIR --out DIR`"
        )
    try:
        payload = torch.load(path, map_location=device, weights_only=True)
    except Exception as exc:
        raise ConfigError(f"{path}: not an EfficientGrasp model ({exc.__class__.__name__}: {exc})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ConfigError(f"{path}: not an EfficientGrasp model (format {FORMAT} expected)")
    model = PSSN(NetConfig.from_dict(payload["net_config"])).to(device)
    state = payload["state"] if "state" in payload else payload["model"]
    missing, unexpected = model.load_state_dict(state, strict=False)
    if unexpected or any(not k.startswith("autoencoder.dec") for k in missing):
        raise ConfigError(f"{path}: weights do not fit the network (missing {missing}, unexpected {unexpected})")
    model.eval()
    return model, payload.get("metadata", {})


def load_init(model, state: dict, first_stage: int, joint: bool = False) -> None:
    """Load ``--init`` weights into ``model``. A head whose input differs (e.g. ``set_geometry`` on a model trained
    without it) keeps its fresh weights, allowed only for a module this run trains (``first_stage`` on)."""
    own = model.state_dict()
    trained = {
        name
        for name, module in model.named_children()
        for stage in range(max(1, first_stage), 4)
        if any(module is m for m in model.stage_modules(stage, joint))
    }
    fitting = {k: v for k, v in state.items() if k in own and own[k].shape == v.shape}
    misfit = sorted(k for k in own if k not in fitting and not k.startswith("autoencoder.dec"))
    frozen = [k for k in misfit if k.split(".")[0] not in trained and first_stage > 0]  # ae on: all trained
    if frozen:
        raise ConfigError(f"--init: weights {frozen} do not fit this network and would not be trained")
    model.load_state_dict({**own, **fitting})


# --- the loop ------------------------------------------------------------------------------------------------------


def progress_log(path: Path, rrd: Path | None, append: bool) -> ProgressLog:
    """progress.csv (one row per epoch) and optionally the same numbers as rerun scalars."""

    def scalars(row: dict) -> list[tuple[str, Any]]:
        return [(f"training/{row['phase']}/{k}", row.get(k)) for k in ("loss", "test_top1", "test_top10")]

    return ProgressLog(path, PROGRESS_FIELDS, rrd, append, "egbench_pssn_training", "steps", scalars)


def train(
    data: Path,
    out: Path,
    config: TrainConfig = TrainConfig(),
    resume: bool = False,
    device: str = "cpu",
    on_epoch: Callable[[dict], None] | None = None,
    rrd: Path | None = None,
    max_epochs: int | None = None,
) -> Path:
    """Train every phase (or continue the run in ``out``); returns the path of ``model.pt``. ``max_epochs``
    stops after that many epochs of this call (for tests and time-boxed runs; ``--resume`` continues)."""
    import torch

    from egbench.hands.folders import gripper_by_name_or_folder
    from egbench_efficientgrasp.networks import PSSN

    data, out = Path(data), Path(out)
    checkpoint_path = out / CHECKPOINT
    previous = run_folder(out, CHECKPOINT, PROGRESS, resume)
    state = None
    if previous is not None:
        state = torch.load(previous, map_location="cpu", weights_only=True)
        config = TrainConfig.from_dict(state["train_config"])
    torch.manual_seed(config.seed)
    hashes = {n: h for n, h in dataset_grippers(data).items() if n not in config.exclude}
    model = PSSN(config.net()).to(device)
    workspaces: dict[str, tuple] = {}  # gripper → its encoder's input (the name is older than UniGrasp's clouds)
    unsupported: dict[str, str] = {}
    folders = gripper_folders(data)  # a gripper the spec gave by path (a generated one) is opened from there
    for name in sorted(hashes):
        try:
            inputs = model.autoencoder.gripper_input(gripper_by_name_or_folder(folders.get(name, name)))
        except UnsupportedGripperError as exc:
            unsupported[name] = str(exc)
            continue
        workspaces[name] = tuple(t.to(device) for t in inputs)
    for folder in config.ae_grippers:  # e.g. generated grippers (egbench gripper generate): a wider gripper space
        try:
            inputs = model.autoencoder.gripper_input(gripper_by_name_or_folder(folder))
        except UnsupportedGripperError:
            continue  # the autoencoder only widens its gripper space; a hand it cannot take is simply not in it
        workspaces[f"ae:{folder}"] = tuple(t.to(device) for t in inputs)
    left_out = [*config.exclude, *unsupported]
    if config.schedule not in ("sequential", "joint"):
        raise ConfigError(f"schedule {config.schedule!r}: sequential or joint")
    if not 0 < config.fraction <= 1:
        raise ConfigError(f"fraction {config.fraction}: in (0, 1]")
    joint = config.schedule == "joint"
    if config.forcing not in FORCING:
        raise ConfigError(f"forcing {config.forcing!r}: one of {', '.join(FORCING)}")
    if config.start not in PHASES:
        raise ConfigError(f"start {config.start!r}: one of {', '.join(PHASES)}")
    from egbench_efficientgrasp.networks import SET_LOSSES

    if config.stage_loss not in SET_LOSSES:
        raise ConfigError(f"stage loss {config.stage_loss!r}: one of {', '.join(SET_LOSSES)}")
    train_samples = subset_by_object(load_samples(data, ("train",), exclude=left_out), config.fraction, config.seed)
    test_samples = load_samples(data, ("test",), exclude=left_out)
    phase_index, epoch, steps, wall_before = PHASES.index(config.start), 0, 0, 0.0
    if state is None and config.init is not None:
        initial, _ = load_model(Path(config.init), device)
        load_init(model, initial.state_dict(), PHASES.index(config.start), joint)
    if state is not None:
        model.load_state_dict(state["model"])
        phase_index, epoch, steps, wall_before = state["phase"], state["epoch"], state["steps"], state["wall_s"]
        torch.set_rng_state(state["torch_rng"])
    views = Views(train_samples, model, device)
    test_views = Views(test_samples, model, device)
    log = progress_log(out / PROGRESS, rrd, append=resume)
    start = time.perf_counter()
    done_here = 0
    features: dict[str, Any] = {}
    cache: dict[str, Any] = {}
    optimiser = None
    hashes = {n: h for n, h in hashes.items() if n in workspaces}
    meta = {"data": str(data), "grippers": hashes, "unsupported": unsupported, "train_config": config.to_dict()}

    def gripper_features():
        model.autoencoder.eval()
        with torch.no_grad():
            return {n: model.autoencoder.feature(inputs) for n, inputs in workspaces.items()}

    def cache_features():
        model.eval()
        h, logits = [], []
        with torch.no_grad():
            for i in range(len(train_samples)):
                xyz, normals, plan = views.batch([i])
                hi, li = model.features(xyz, normals, features[train_samples[i].gripper][None], plan)
                h.append(hi[0])
                logits.append(li[0])
        return {"h": h, "logits": logits, "g": features}

    def make_optimiser(phase: str):
        if phase == "ae":
            return torch.optim.Adam(model.autoencoder.parameters(), lr=config.ae_lr)
        params = [p for m in model.stage_modules(PHASES.index(phase), joint) for p in m.parameters()]
        return torch.optim.Adam(params, lr=config.lr)

    try:
        while phase_index < len(PHASES):
            phase = PHASES[phase_index]
            if phase != "ae" and not features:
                features = gripper_features()
            if phase in ("stage2", "stage3") and not cache and epoch < config.epochs(phase):
                cache = cache_features()
            if optimiser is None:
                optimiser = make_optimiser(phase)
                if state is not None and state.get("optimiser") is not None:
                    optimiser.load_state_dict(state["optimiser"])
                state = None
            stage = PHASES.index(phase)
            indices = [i for i, s in enumerate(train_samples) if phase == "ae" or len(s.truth) >= stage]
            if epoch < config.epochs(phase) and (phase == "ae" or indices):
                if max_epochs is not None and done_here >= max_epochs:
                    break
                rng = np.random.default_rng([config.seed, phase_index, epoch])
                losses = []
                model.eval()
                if phase == "ae":
                    model.autoencoder.train()
                    inputs = [workspaces[name] for name in sorted(workspaces)]
                    for _ in range(config.ae_steps_per_epoch):
                        loss = model.autoencoder.ae_loss(inputs, rng, config.ae_rows, config.ae_clouds)
                        optimiser.zero_grad()
                        loss.backward()
                        optimiser.step()
                        losses.append(loss.detach().item())
                        steps += 1
                else:
                    for module in model.stage_modules(stage, joint):
                        module.train()
                    order = rng.permutation(indices)
                    for b in range(0, len(order), config.batch_size):
                        chunk = [int(i) for i in order[b : b + config.batch_size]]
                        rotation_rng = rng if config.rotate else None
                        loss = stage_step(
                            model,
                            views,
                            features,
                            cache,
                            chunk,
                            stage,
                            rng,
                            optimiser,
                            rotation_rng,
                            joint,
                            config.forcing,
                            config.stage_loss,
                        )
                        losses.append(loss)
                        steps += 1
                epoch += 1
                done_here += 1
                top1 = top10 = None
                evaluate_now = epoch % max(1, config.eval_every) == 0 or epoch == config.epochs(phase)
                if phase != "ae" and test_samples and evaluate_now:
                    hits = stage_hits(model, test_views, features, _stage_groups(test_samples, stage), 8, stage)
                    scored = [h[stage] for h in hits.values() if stage in h]
                    if scored:
                        top1 = float(np.mean([a for a, _ in scored]))
                        top10 = float(np.mean([b for _, b in scored]))
                wall = wall_before + time.perf_counter() - start
                row = {
                    "phase": phase,
                    "epoch": epoch,
                    "steps": steps,
                    "loss": float(np.mean(losses)) if losses else float("nan"),
                    "test_top1": "" if top1 is None else f"{top1:.4f}",
                    "test_top10": "" if top10 is None else f"{top10:.4f}",
                    "wall_s": round(wall, 1),
                }
                log.write(row)
                save_atomic(
                    {
                        "format": FORMAT,
                        "net_config": model.config.to_dict(),
                        "train_config": config.to_dict(),
                        "model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
                        "optimiser": optimiser.state_dict(),
                        "phase": phase_index,
                        "epoch": epoch,
                        "steps": steps,
                        "wall_s": wall,
                        "torch_rng": torch.get_rng_state(),
                    },
                    checkpoint_path,
                )
                if on_epoch is not None:
                    on_epoch(row)
                continue
            phase_index += 1
            epoch = 0
            optimiser = None
            if phase == "ae":
                features = {}  # the encoder changed: every gripper's feature again
            if phase == "stage1":
                cache = {}  # the backbone changed: every view's features again
    finally:
        log.close()
    wall = wall_before + time.perf_counter() - start
    model_path = out / MODEL
    save_atomic(
        model_payload(
            model, {**meta, "wall_s": round(wall, 1), "steps": steps, "complete": phase_index >= len(PHASES)}
        ),
        model_path,
    )
    return model_path


def object_of(key: str) -> str:
    """The object of a view key (``gripper/object_set/object/vNNN`` → ``object_set/object``)."""
    parts = key.split("/")
    return "/".join(parts[1:-1]) if len(parts) > 2 else key


def subset_by_object(samples: list[Sample], fraction: float, seed: int) -> list[Sample]:
    """The samples of a seeded random ``fraction`` of the objects (every view and gripper of each kept)."""
    if fraction >= 1:
        return samples
    objects = sorted({object_of(s.key) for s in samples})
    rng = np.random.default_rng([seed, 12])
    count = max(1, round(fraction * len(objects)))
    kept = set(rng.permutation(objects)[:count].tolist())
    return [s for s in samples if object_of(s.key) in kept]


def _stage_groups(samples: list[Sample], stage: int) -> dict[int, list[int]]:
    return group_by_fingers(samples, [i for i, s in enumerate(samples) if len(s.truth) >= stage])
