"""EfficientGrasp's networks (paper §IV-A/B, DESIGN §6) in plain PyTorch.

- ``WorkspaceAutoencoder``: a gripper's fingertip workspace, L rows of N fingertips in the palm frame, padded to
  ``max_fingers`` (missing fingers are zeros, flagged by mask channels), through six 1×1 convolutions
  (64-64-128-128-256-256, BatchNorm + ReLU) and a max-pool over rows → a 256-d gripper feature; the decoder (FC
  512 → 1024 → L_dec·3·max_fingers, linear last) reconstructs rows, trained with ``coupled_chamfer``.
- ``PointNet2Seg``: a PointNet++ segmentation backbone (set abstraction levels, then feature propagation back to
  every point) → per-point features. Sampling and grouping indices (``PointNet2Seg.plan``) depend only on the
  points, so they can be computed once per view.
- ``PSSN``: the point set selection network. The gripper feature is tiled and fused with the point features; stage
  1 scores every point and keeps the top k₁ (the pool); stage 2 scores pairs of pool points and keeps k₂; stage 3
  extends each kept pair by a pool point and keeps k₃; a hand with N > 3 fingers continues greedily with the
  stage-3 head (it scores sets of any size). Unlike the original code, the pair and triple heads see each member's
  position relative to the set's centroid, its height above the table and its normal beside the learned features,
  and the losses are on logits (``listnet_loss``).
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import torch
from torch import nn

from egbench_efficientgrasp import ops

MATCH_RADIUS = 0.005  # m: a proposed point is right within 5 mm of a ground-truth point (the paper's Top-k)


@dataclasses.dataclass(frozen=True)
class NetConfig:
    """Sizes of every network. ``small`` is the CPU default, ``paper`` the paper's (k₁ 1024, k₂ = k₃ 512) with
    the original code's five set-abstraction levels, ``tiny`` for tests."""

    feature: str = "efficientgrasp"  # the gripper feature: efficientgrasp, unigrasp, unigrasp-insufficient
    max_fingers: int = 5
    decoder_rows: int = 256
    workspace_scale: float = 10.0  # m → dm inside the autoencoder
    position_scale: float = 10.0  # m → dm for the heads
    sa_npoint: tuple[int, ...] = (256, 64, 16)
    sa_radius: tuple[float, ...] = (0.02, 0.05, 0.12)
    sa_nsample: tuple[int, ...] = (16, 16, 16)
    sa_mlp: tuple[tuple[int, ...], ...] = ((32, 32, 64), (64, 64, 128), (128, 128, 128))
    fp_mlp: tuple[tuple[int, ...], ...] = ((128, 128), (128, 64), (64, 64))  # coarsest level first
    fused: int = 64
    head_hidden: int = 64
    k1: int = 64
    k2: int = 32
    k3: int = 32
    set_geometry: bool = False  # the pair/triple heads also see each set's normal geometry (SetHead)
    set_prior: bool = False  # the pair/triple heads' logits start from an antipodality score (SetHead, grip_prior)
    cloud_points: int = 2048  # unigrasp: points of each operation mode's link cloud
    cloud_decoder_points: int = 512  # unigrasp: points the cloud decoder reconstructs

    @staticmethod
    def named(name: str) -> NetConfig:
        if name == "small":
            return NetConfig()
        if name == "paper":
            return NetConfig(
                sa_npoint=(512, 128, 64, 16, 4),
                sa_radius=(0.01, 0.02, 0.04, 0.08, 0.20),
                sa_nsample=(32, 32, 32, 32, 32),
                sa_mlp=((32, 32, 64), (64, 64, 128), (128, 128, 256), (256, 256, 512), (512, 512, 1024)),
                fp_mlp=((256, 256), (256, 256), (256, 128), (128, 128), (128, 128, 64)),
                fused=256,
                head_hidden=256,
                k1=1024,
                k2=512,
                k3=512,
            )
        if name == "tiny":  # for tests
            return NetConfig(
                decoder_rows=32,
                sa_npoint=(64, 16),
                sa_radius=(0.03, 0.08),
                sa_nsample=(8, 8),
                sa_mlp=((16, 16, 32), (32, 32, 64)),
                fp_mlp=((64, 32), (32, 32)),
                fused=32,
                head_hidden=32,
                k1=16,
                k2=8,
                k3=8,
                cloud_points=256,
                cloud_decoder_points=64,
            )
        raise ValueError(f"unknown network config {name!r}; known: small, paper, tiny")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @staticmethod
    def from_dict(data: dict[str, Any]) -> NetConfig:
        fields = {f.name for f in dataclasses.fields(NetConfig)}
        clean = {}
        for key, value in data.items():
            if key not in fields:
                continue
            if isinstance(value, list):
                value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
            clean[key] = value
        return NetConfig(**clean)


# --- the gripper feature -------------------------------------------------------------------------------------------
#
# A gripper encoder has ``dim`` (the feature's size), ``gripper_input(gripper)`` (its input tensors, or
# ``UnsupportedGripperError``), ``feature(inputs)`` (the feature, in eval mode for inference) and
# ``ae_loss(inputs of every gripper, rng, rows, n_clouds)`` (one autoencoder training step's loss). EfficientGrasp's
# is the workspace autoencoder below; UniGrasp's the link-cloud autoencoder of ``egbench_unigrasp.feature``.

GRIPPER_FEATURES = ("efficientgrasp", "unigrasp", "unigrasp-insufficient")


def gripper_encoder(config: NetConfig) -> nn.Module:
    """The gripper-feature network that ``config.feature`` names."""
    if config.feature == "efficientgrasp":
        return WorkspaceAutoencoder(config)
    if config.feature in GRIPPER_FEATURES:
        from egbench_unigrasp.feature import PointCloudAutoencoder

        return PointCloudAutoencoder(config)
    raise ValueError(f"unknown gripper feature {config.feature!r}; known: {', '.join(GRIPPER_FEATURES)}")


def pad_workspace(tips: torch.Tensor, max_fingers: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(L, N, 3) fingertips → ((L, max_fingers, 3) zero-padded, (max_fingers,) bool mask of real fingers)."""
    L, N, _ = tips.shape
    if max_fingers < N:
        raise ValueError(f"a {N}-finger hand: the workspace encoder takes at most {max_fingers} fingers")
    padded = torch.zeros(L, max_fingers, 3, dtype=tips.dtype, device=tips.device)
    padded[:, :N] = tips
    mask = torch.zeros(max_fingers, dtype=torch.bool, device=tips.device)
    mask[:N] = True
    return padded, mask


def coupled_chamfer(
    a: torch.Tensor, b: torch.Tensor, mask: torch.Tensor | None = None, per_point: bool = False
) -> torch.Tensor:
    """Chamfer distance between two fingertip workspaces (B, L₁, N, 3) and (B, L₂, N, 3), mean over rows.

    Coupled (the default): rows are matched as wholes — a row's distance to the other workspace is the smallest
    sum over fingers of squared point distances to one row there — symmetric. ``per_point=True`` matches each
    finger's points on their own (the paper's formula as printed), which a reconstruction can satisfy while
    pairing the fingers' points up wrongly. ``mask`` (B, N) leaves padded fingers out.
    """
    if mask is not None:
        keep = mask[:, None, :, None].to(a.dtype)
        a, b = a * keep, b * keep
    if per_point:
        d = ((a.unsqueeze(2) - b.unsqueeze(1)) ** 2).sum(-1)  # (B, L1, L2, N)
        return (d.min(dim=2).values.mean(dim=1) + d.min(dim=1).values.mean(dim=1)).sum(-1)
    # a row is one point in R^{3N}: the sum over fingers of squared distances is the squared distance of rows
    rows = torch.cdist(a.flatten(2), b.flatten(2)) ** 2  # (B, L1, L2)
    return rows.min(dim=2).values.mean(dim=1) + rows.min(dim=1).values.mean(dim=1)


class WorkspaceAutoencoder(nn.Module):
    dim = 256

    def __init__(self, config: NetConfig):
        super().__init__()
        self.config = config
        F = config.max_fingers
        widths = (64, 64, 128, 128, 256, 256)
        layers: list[nn.Module] = []
        previous = 4 * F  # xyz of every finger + its mask flag
        for width in widths:
            layers += [nn.Conv1d(previous, width, 1), nn.BatchNorm1d(width), nn.ReLU()]
            previous = width
        self.encoder = nn.Sequential(*layers)
        self.decoder = nn.Sequential(
            nn.Linear(256, 512),
            nn.ReLU(),
            nn.Linear(512, 1024),
            nn.ReLU(),
            nn.Linear(1024, config.decoder_rows * 3 * F),
        )

    def encode(self, tips: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, L, F, 3) padded fingertips (metres, palm frame) and (B, F) masks → (B, 256)."""
        B, L, F, _ = tips.shape
        x = tips * self.config.workspace_scale
        flags = mask[:, None, :, None].to(x.dtype).expand(B, L, F, 1)
        rows = torch.cat([x, flags], dim=-1).reshape(B, L, 4 * F).transpose(1, 2)
        return self.encoder(rows).max(dim=2).values

    def decode(self, feature: torch.Tensor) -> torch.Tensor:
        """(B, 256) → (B, decoder_rows, F, 3) fingertips in metres."""
        out = self.decoder(feature).reshape(len(feature), self.config.decoder_rows, self.config.max_fingers, 3)
        return out / self.config.workspace_scale

    def loss(self, tips: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Coupled Chamfer of the reconstruction, in the scaled units (dm²), mean over the batch."""
        s = self.config.workspace_scale
        return coupled_chamfer(self.decode(self.encode(tips, mask)) * s, tips * s, mask).mean()

    def gripper_input(self, gripper) -> tuple[torch.Tensor, torch.Tensor]:
        """The padded fingertip workspace (4096 rows) and its finger mask."""
        from egbench.errors import UnsupportedGripperError
        from egbench.hands.workspace import fingertip_workspace

        if gripper.n_fingers > self.config.max_fingers:
            raise UnsupportedGripperError(
                f"efficientgrasp: {gripper.name} has {gripper.n_fingers} fingers; the model takes at most "
                f"{self.config.max_fingers}"
            )
        tips = torch.as_tensor(fingertip_workspace(gripper, rows=4096).tips_palm, dtype=torch.float32)
        return pad_workspace(tips, self.config.max_fingers)

    def feature(self, inputs: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
        tips, mask = inputs
        return self.encode(tips[None], mask[None])[0]

    def ae_loss(self, inputs: list, rng, rows: int, n_clouds: int = 0) -> torch.Tensor:
        """One step: ``rows`` random rows of every gripper's workspace (``n_clouds`` is UniGrasp's)."""
        tips, masks = [], []
        for t, m in inputs:
            chosen = torch.as_tensor(rng.choice(len(t), size=min(rows, len(t)), replace=False))
            tips.append(t[chosen])
            masks.append(m)
        return self.loss(torch.stack(tips), torch.stack(masks))


# --- the object backbone -------------------------------------------------------------------------------------------


def _mlp2d(widths: tuple[int, ...], previous: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in widths:
        layers += [nn.Conv2d(previous, width, 1), nn.BatchNorm2d(width), nn.ReLU()]
        previous = width
    return nn.Sequential(*layers)


def _mlp1d(widths: tuple[int, ...], previous: int, last_plain: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, width in enumerate(widths):
        layers.append(nn.Conv1d(previous, width, 1))
        if not (last_plain and i == len(widths) - 1):
            layers += [nn.BatchNorm1d(width), nn.ReLU()]
        previous = width
    return nn.Sequential(*layers)


Plan = list[torch.Tensor]  # per level: centres, ball; then per level fine-from-coarse: nn index, nn weight


class PointNet2Seg(nn.Module):
    """PointNet++ (single-scale grouping) segmentation backbone: (B, M, 3) points and normals → (B, M, C)."""

    def __init__(self, config: NetConfig):
        super().__init__()
        self.config = config
        n = len(config.sa_npoint)
        if not (len(config.sa_radius) == len(config.sa_nsample) == len(config.sa_mlp) == len(config.fp_mlp) == n):
            raise ValueError("sa_npoint, sa_radius, sa_nsample, sa_mlp and fp_mlp need one entry per level")
        self.sa = nn.ModuleList()
        widths = [3]  # level 0 features: the normals
        for mlp in config.sa_mlp:
            self.sa.append(_mlp2d(mlp, widths[-1] + 3))
            widths.append(mlp[-1])
        self.fp = nn.ModuleList()
        coarse = widths[-1]
        for level, mlp in zip(range(n - 1, -1, -1), config.fp_mlp, strict=True):
            self.fp.append(_mlp1d(mlp, coarse + widths[level]))
            coarse = mlp[-1]
        self.out_features = coarse

    @torch.no_grad()
    def plan(self, xyz: torch.Tensor) -> Plan:
        """Sampling, grouping and interpolation indices for (B, M, 3) points (rigid-motion invariant)."""
        c = self.config
        levels = [xyz]
        plan: Plan = []
        for npoint, radius, nsample in zip(c.sa_npoint, c.sa_radius, c.sa_nsample, strict=True):
            centres = ops.farthest_point_sampling(levels[-1], npoint)
            centre_xyz = ops.gather(levels[-1], centres)
            plan += [centres, ops.ball_query(levels[-1], centre_xyz, radius, nsample)]
            levels.append(centre_xyz)
        for level in range(len(c.sa_npoint) - 1, -1, -1):
            index, weight = ops.three_nn(levels[level], levels[level + 1])
            plan += [index, weight]
        return plan

    def forward(self, xyz: torch.Tensor, normals: torch.Tensor, plan: Plan | None = None) -> torch.Tensor:
        c = self.config
        plan = plan if plan is not None else self.plan(xyz)
        n = len(c.sa_npoint)
        xyzs, feats = [xyz], [normals]
        for level in range(n):
            centres, ball = plan[2 * level], plan[2 * level + 1]
            centre_xyz = ops.gather(xyzs[-1], centres)
            local = (ops.gather(xyzs[-1], ball) - centre_xyz.unsqueeze(2)) / c.sa_radius[level]
            grouped = torch.cat([local, ops.gather(feats[-1], ball)], dim=-1)  # (B, S, ns, 3 + C)
            out = self.sa[level](grouped.permute(0, 3, 1, 2)).max(dim=-1).values  # (B, C', S)
            xyzs.append(centre_xyz)
            feats.append(out.transpose(1, 2))
        coarse = feats[-1]
        for step, level in enumerate(range(n - 1, -1, -1)):
            index, weight = plan[2 * n + 2 * step], plan[2 * n + 2 * step + 1]
            up = ops.interpolate(coarse, index, weight)
            coarse = self.fp[step](torch.cat([up, feats[level]], dim=-1).transpose(1, 2)).transpose(1, 2)
        return coarse


# --- PSSN ----------------------------------------------------------------------------------------------------------


class SetHead(nn.Module):
    """Scores sets of points of any size: each member's fused feature, position relative to the set's centroid,
    height and normal through a shared MLP; max- and mean-pooled with the gripper feature → one logit.

    With ``geometry`` each member also gets the set's contact geometry as explicit numbers (the GQS-like terms an
    antipodal or force-closure test reads): the cosine between its normal and the direction from the centroid to
    it, its normal's dot product with the set's mean normal, and the length of that mean normal. A per-member
    MLP followed by pooling can only approximate such products of two members' inputs, and on 81 training views
    it did not (docs/efficientgrasp.md, "Stage 2's loss")."""

    def __init__(self, fused: int, hidden: int, gripper: int = 256, geometry: bool = False, prior: bool = False):
        super().__init__()
        self.geometry = geometry
        # ``prior``: the logit starts as an antipodality score (``grip_prior``) times a learned scale, the MLP adding
        # a residual, so that an untrained or undertrained head already ranks sets as the plain geometry does
        self.prior_scale = nn.Parameter(torch.tensor(PRIOR_SCALE)) if prior else None
        extra = 8 + (3 if geometry else 0)
        self.member = nn.Sequential(nn.Linear(fused + extra, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU())
        self.gripper = nn.Linear(gripper, hidden)
        self.score = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, h: torch.Tensor, xyz: torch.Tensor, normals: torch.Tensor, g: torch.Tensor) -> torch.Tensor:
        """h (B, K, s, D), xyz (B, K, s, 3) scaled, normals (B, K, s, 3), g (B, 256) → (B, K) logits."""
        rel = xyz - xyz.mean(dim=2, keepdim=True)
        distance = rel.norm(dim=-1, keepdim=True)
        parts = [h, rel, distance, xyz[..., 2:3], normals]
        if self.geometry:
            parts += set_geometry(rel, distance, normals)
        e = self.member(torch.cat(parts, dim=-1))
        gripper = self.gripper(g)[:, None, :].expand(-1, e.shape[1], -1)
        logit = self.score(torch.cat([e.max(dim=2).values, e.mean(dim=2), gripper], dim=-1)).squeeze(-1)
        if self.prior_scale is not None:
            logit = logit + self.prior_scale * grip_prior(rel, distance, normals)
        return logit


PRIOR_SCALE = 5.0  # logits per unit of grip_prior at the start (its range is [-2, 1])


def grip_prior(rel: torch.Tensor, distance: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
    """(B, K) how antipodal each set is: the mean over members of cos(normal, centroid → member) minus the length
    of the mean normal. 1 for an antipodal pair (normals opposed, along the line between the contacts) or three
    contacts at 120° with normals pointing out from the centre; low for contacts on one face."""
    along, _, length = set_geometry(rel, distance, normals)
    return along.mean(dim=2).squeeze(-1) - length[:, :, 0, 0]


def set_geometry(rel: torch.Tensor, distance: torch.Tensor, normals: torch.Tensor) -> list[torch.Tensor]:
    """Per member (B, K, s, 1) each: cos(normal, centroid → member), the dot product of its normal with the set's
    mean normal (a pair: (1 + n₁·n₂)/2) and the mean normal's length (1 for parallel normals, 0 for opposed ones,
    an antipodal pair). The mean normal is not normalised: it vanishes for exactly the sets that matter."""
    outward = rel / distance.clamp_min(1e-6)
    mean_normal = normals.mean(dim=2, keepdim=True)
    along = (normals * outward).sum(-1, keepdim=True)
    agree = (normals * mean_normal).sum(-1, keepdim=True)
    return [along, agree, mean_normal.norm(dim=-1, keepdim=True).expand_as(along)]


@dataclasses.dataclass
class Proposal:
    """What the PSSN chose for a batch: per stage the kept index sets (B, k, s) and their logits (B, k)."""

    point_logits: torch.Tensor  # (B, M) stage-1 logits of every point
    sets: list[torch.Tensor]  # stage s (1-based) → (B, k_s, s) point indices, best first
    scores: list[torch.Tensor]  # (B, k_s) logits of those sets
    features: torch.Tensor | None = None  # (B, M, D) fused per-point features (to score other sets with)


def pair_grid(k: int, device) -> torch.Tensor:
    """(k(k-1)/2, 2) pool positions i < j."""
    return torch.tensor(list(itertools.combinations(range(k), 2)), dtype=torch.long, device=device).reshape(-1, 2)


def extend(sets: torch.Tensor, pool: torch.Tensor, n_points: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Every kept set (B, K, s) extended by every pool point (B, P) → (B, K·P, s + 1) and a validity mask
    (no repeated member; the same set reached twice is kept once)."""
    B, K, s = sets.shape
    P = pool.shape[1]
    grown = torch.cat([sets.unsqueeze(2).expand(B, K, P, s), pool[:, None, :, None].expand(B, K, P, 1)], dim=-1)
    grown = grown.reshape(B, K * P, s + 1)
    valid = ~(grown[..., :s] == grown[..., s:]).any(-1)
    return grown, valid & first_occurrence(grown, n_points)


def first_occurrence(sets: torch.Tensor, n_points: int) -> torch.Tensor:
    """(B, K, s) → (B, K) True where a set (as a set of indices) has not appeared earlier in its row."""
    key = torch.zeros(sets.shape[:2], dtype=torch.long, device=sets.device)
    for column in sets.sort(dim=-1).values.unbind(-1):
        key = key * n_points + column
    order = key.argsort(dim=1, stable=True)
    sorted_key = key.gather(1, order)
    repeat = torch.zeros_like(sorted_key, dtype=torch.bool)
    repeat[:, 1:] = sorted_key[:, 1:] == sorted_key[:, :-1]
    out = torch.ones_like(repeat)
    out.scatter_(1, order, ~repeat)
    return out


class PSSN(nn.Module):
    def __init__(self, config: NetConfig):
        super().__init__()
        self.config = config
        self.autoencoder = gripper_encoder(config)
        G = self.autoencoder.dim
        self.backbone = PointNet2Seg(config)
        self.fuse = _mlp1d((config.fused, config.fused), self.backbone.out_features + G)
        H = config.head_hidden
        self.stage1 = _mlp1d((H, H // 2, 1), config.fused + 7, last_plain=True)
        self.stage2 = SetHead(config.fused, H, G, config.set_geometry, config.set_prior)
        self.stage3 = SetHead(config.fused, H, G, config.set_geometry, config.set_prior)

    def stage_modules(self, stage: int, joint: bool = False) -> list[nn.Module]:
        """The modules a stage trains (sequential schedule): stage 1 the backbone, fusion and point head; with
        ``joint``, stage 1 trains the pair and triple heads too."""
        if joint and stage == 1:
            return [self.backbone, self.fuse, self.stage1, self.stage2, self.stage3]
        return {1: [self.backbone, self.fuse, self.stage1], 2: [self.stage2], 3: [self.stage3]}[stage]

    def gripper_feature(self, tips: torch.Tensor) -> torch.Tensor:
        """(L, N, 3) workspace → (256,) feature (the encoder as it is: call in eval mode for inference)."""
        padded, mask = pad_workspace(tips, self.config.max_fingers)
        return self.autoencoder.encode(padded[None], mask[None])[0]

    def feature_of(self, gripper) -> torch.Tensor:
        """The gripper feature of a ``Gripper`` with this model's gripper encoder (``autoencoder.dim`` long); raises
        ``UnsupportedGripperError`` for a hand the encoder cannot represent. Call in eval mode, under no_grad."""
        device = next(self.parameters()).device
        return self.autoencoder.feature(tuple(t.to(device) for t in self.autoencoder.gripper_input(gripper)))

    def features(
        self, xyz: torch.Tensor, normals: torch.Tensor, g: torch.Tensor, plan: Plan | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, M, 3) points (table at z = 0, centred in x and y), normals and (B, 256) gripper features →
        fused per-point features (B, M, D) and stage-1 logits (B, M)."""
        f = self.backbone(xyz, normals, plan)
        tiled = g[:, None, :].expand(-1, f.shape[1], -1)
        h = self.fuse(torch.cat([f, tiled], dim=-1).transpose(1, 2))  # (B, D, M)
        extra = torch.cat([xyz * self.config.position_scale, xyz[..., 2:3] * self.config.position_scale, normals], -1)
        logits = self.stage1(torch.cat([h, extra.transpose(1, 2)], dim=1)).squeeze(1)
        return h.transpose(1, 2), logits

    def score_sets(
        self, stage: int, h: torch.Tensor, xyz: torch.Tensor, normals: torch.Tensor, g: torch.Tensor, sets: torch.Tensor
    ) -> torch.Tensor:
        """Logits (B, K) of index sets (B, K, s) with the stage's head (3 for every size from 3 on)."""
        head = self.stage2 if stage == 2 else self.stage3
        scale = self.config.position_scale
        return head(ops.gather(h, sets), ops.gather(xyz, sets) * scale, ops.gather(normals, sets), g)

    def propose(
        self,
        xyz: torch.Tensor,
        normals: torch.Tensor,
        g: torch.Tensor,
        n_fingers: int,
        plan: Plan | None = None,
        k: tuple[int, int, int] | None = None,
        span: torch.Tensor | None = None,
    ) -> Proposal:
        """Run the stages for an N-finger hand: top k₁ points, k₂ pairs, then k₃ sets of each size up to N.
        ``span`` (B, 2): the smallest and largest distance in metres two contacts of a set may have (the rule the
        labeller draws its candidates by, ``egbench.grasp.candidates.spannable``); sets outside it are never kept."""
        k1, k2, k3 = k or (self.config.k1, self.config.k2, self.config.k3)
        h, logits = self.features(xyz, normals, g, plan)
        M = xyz.shape[1]
        s1, pool = logits.topk(min(k1, M), dim=1)
        sets, scores = [pool.unsqueeze(-1)], [s1]
        if n_fingers < 2:
            return Proposal(logits, sets, scores, h)
        grid = pair_grid(pool.shape[1], xyz.device)
        pairs = pool[:, grid]  # (B, P, 2)
        s2 = self.score_sets(2, h, xyz, normals, g, pairs)
        if span is not None:
            s2 = s2.masked_fill(~within_span(xyz, pairs, span), float("-inf"))
        s2, keep = s2.topk(min(k2, s2.shape[1]), dim=1)
        current = pairs.gather(1, keep.unsqueeze(-1).expand(-1, -1, 2))
        sets.append(current)
        scores.append(s2)
        for _ in range(3, n_fingers + 1):
            grown, valid = extend(current, pool, M)
            if span is not None:
                valid = valid & within_span(xyz, grown, span)
            s = self.score_sets(3, h, xyz, normals, g, grown).masked_fill(~valid, float("-inf"))
            s, keep = s.topk(min(k3, s.shape[1]), dim=1)
            current = grown.gather(1, keep.unsqueeze(-1).expand(-1, -1, grown.shape[-1]))
            sets.append(current)
            scores.append(s)
        return Proposal(logits, sets, scores, h)


def within_span(xyz: torch.Tensor, sets: torch.Tensor, span: torch.Tensor) -> torch.Tensor:
    """(B, K) whether every two members of each index set (B, K, s) lie between ``span`` (B, 2) min and max apart."""
    p = ops.gather(xyz, sets)  # (B, K, s, 3)
    d = (p.unsqueeze(3) - p.unsqueeze(2)).norm(dim=-1)  # (B, K, s, s)
    apart = ~torch.eye(sets.shape[-1], dtype=torch.bool, device=sets.device)
    low, high = span[:, 0, None, None, None], span[:, 1, None, None, None]
    return ((d >= low) | ~apart).all(-1).all(-1) & (d <= high).all(-1).all(-1)


# --- losses and matching -------------------------------------------------------------------------------------------


def listnet_loss(logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor | None = None) -> torch.Tensor:
    """ListNet top-one cross-entropy on logits: −Σ t log softmax(z), t the targets normalised per row; rows
    without a positive are left out. logits/target (B, K) → scalar (0 when no row counts)."""
    if valid is not None:
        logits = logits.masked_fill(~valid, float("-inf"))
        target = target * valid
    target = target.to(logits.dtype)
    total = target.sum(dim=1)
    rows = total > 0
    if not rows.any():
        return logits.masked_fill(~torch.isfinite(logits), 0.0).sum() * 0.0  # 0, not -inf·0 (masked candidates)
    log_p = torch.log_softmax(logits[rows], dim=1)
    t = target[rows] / total[rows, None]
    return -(t * log_p.masked_fill(t == 0, 0.0)).sum(dim=1).mean()


SET_LOSSES = ("listnet", "bce")


def bce_set_loss(
    logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor | None = None, hard: int = 64
) -> torch.Tensor:
    """Balanced binary cross-entropy on logits with hard negatives, per row: the mean over its positives of
    softplus(−z), plus the mean over its ``hard`` highest-scored negatives of softplus(z), plus the mean over all
    its negatives. Rows without a positive are left out (0 when none counts), as in ``listnet_loss``.

    The alternative to ListNet for many candidates and few positives: each positive and each of the wrong sets the
    head ranks highest gets a gradient of its own size, not a share of one softmax. Measured no better than ListNet
    on the small dataset (docs/efficientgrasp.md, "Stage 2's loss"), where the highest-scored "wrong" pairs are
    mostly good grasps the labeller never checked."""
    if valid is None:
        valid = torch.ones_like(target, dtype=torch.bool)
    positive = (target > 0) & valid
    negative = (target <= 0) & valid
    rows = positive.any(dim=1)
    if not rows.any():
        return logits.masked_fill(~torch.isfinite(logits), 0.0).sum() * 0.0
    z, positive, negative = logits[rows], positive[rows], negative[rows]
    zero = torch.zeros_like(z)
    pos_term = torch.where(positive, nn.functional.softplus(-z), zero).sum(1) / positive.sum(1)
    n_neg = negative.sum(1).clamp_min(1)
    all_neg = torch.where(negative, nn.functional.softplus(z), zero).sum(1) / n_neg
    count = min(hard, z.shape[1])
    hardest = z.masked_fill(~negative, float("-inf")).topk(count, dim=1).values
    taken = torch.isfinite(hardest)
    hard_term = torch.where(taken, nn.functional.softplus(hardest.masked_fill(~taken, 0.0)), zero[:, :count])
    hard_term = hard_term.sum(1) / taken.sum(1).clamp_min(1)
    return (pos_term + hard_term + all_neg).mean()


def set_loss(name: str, logits: torch.Tensor, target: torch.Tensor, valid: torch.Tensor | None = None):
    """The stage 2/3 loss ``name`` (``SET_LOSSES``)."""
    if name == "listnet":
        return listnet_loss(logits, target, valid)
    if name == "bce":
        return bce_set_loss(logits, target, valid)
    raise ValueError(f"unknown stage loss {name!r}; known: {', '.join(SET_LOSSES)}")


def near_truth(xyz: torch.Tensor, truth: torch.Tensor, radius: float = MATCH_RADIUS) -> torch.Tensor:
    """(B, M, 3) points and (B, G, s) truth sets → (B, M, G, s) bool: point m within ``radius`` of member s of set g."""
    B, G, s = truth.shape
    members = ops.gather(xyz, truth.reshape(B, G * s))
    return (torch.cdist(xyz, members) <= radius).reshape(B, -1, G, s)


def match_sets(
    xyz: torch.Tensor, sets: torch.Tensor, truth: torch.Tensor, truth_mask: torch.Tensor, radius: float = MATCH_RADIUS
) -> torch.Tensor:
    """Whether each index set (B, K, s) matches a ground-truth set (B, G, s) (``truth_mask`` (B, G) marks real
    ones) with every member within ``radius`` of a distinct member, under any assignment → (B, K) bool."""
    B, K, s = sets.shape
    G = truth.shape[1]
    if G == 0:
        return torch.zeros(B, K, dtype=torch.bool, device=sets.device)
    near = near_truth(xyz, truth, radius).reshape(B, -1, G * s).to(torch.uint8)
    members = [ops.gather(near, sets[..., i]).reshape(B, K, G, s).bool() for i in range(s)]
    out = torch.zeros(B, K, G, dtype=torch.bool, device=sets.device)
    for perm in itertools.permutations(range(s)):
        hit = members[0][..., perm[0]]
        for i in range(1, s):
            hit = hit & members[i][..., perm[i]]
        out |= hit
    return (out & truth_mask[:, None, :]).any(-1)
