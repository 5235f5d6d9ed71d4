"""The ``efficientgrasp`` contact generator: the PSSN on the observed cloud, conditioned on the gripper's
fingertip-workspace feature (computed once per gripper folder content hash and cached).

torch is imported when the generator is first used, not when the plugin is listed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict, Field

from egbench.config.versioned import Versioned
from egbench.errors import ConfigError
from egbench.grasp.completion import COMPLETION_CHOICES, Completion, complete_cloud
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, ObjectCloud, PointScores, Proposals

CHECKPOINT_DIR = Path(__file__).parent / "checkpoints"
SHIPPED = "small.pt"


def shipped_model_path() -> Path:
    return CHECKPOINT_DIR / SHIPPED


class EfficientGraspConfig(Versioned):
    """Fields in ``ADDED`` are dumped only when set, so suites without them keep their trial ids."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    ADDED = ("pool",)
    checkpoint: str | None = Field(None, description="model.pt to use (default: the shipped small model)")
    top_k: int = Field(20, ge=1, description="how many ranked sets are returned")
    k1: int | None = Field(None, ge=1, description="points kept by stage 1 (default: the model's)")
    k2: int | None = Field(None, ge=1, description="pairs kept by stage 2 (default: the model's)")
    k3: int | None = Field(None, ge=1, description="sets kept by stage 3 and later (default: the model's)")
    device: str = Field("cpu", description="torch device")
    feasible: bool = Field(
        True,
        description="keep only sets the hand could span (the random generator's filters: min_separation, the "
        "workspace span and signature) and add `candidates` random feasible sets for the network to score",
    )
    candidates: int = Field(
        32768, ge=0, description="random N-tuples drawn, filtered and scored by the network (as many as `random`)"
    )
    pool: int = Field(
        0,
        ge=0,
        description="draw the `candidates` random sets among the `pool` points stage 1 scores highest, so that the "
        "network's point scores choose where contacts go (0, the default: among every point of the cloud)",
    )
    min_separation: float = Field(0.01, ge=0, description="smallest distance between two contacts (m)")
    signature_tolerance: float = Field(0.01, gt=0, description="the workspace signature filter's tolerance (m)")
    diversity: float = Field(
        0.0, ge=0, description="a set whose every member lies this close to a better set's is dropped (m); 0: off"
    )
    rank: Literal["network", "blend", "gqs"] = Field(
        "gqs",
        description="order of the returned sets: the network's score, GQS, or the sum of both as z-scores "
        "(blend); gqs by default while the network's own ranking measures worse in trials (docs/efficientgrasp.md)",
    )
    complete: Completion = Field(
        "mirror",
        description=f"{COMPLETION_CHOICES}. Default 'mirror': the whole-surface clouds the network was trained on "
        "have the far side too (docs/efficientgrasp.md, 'The unseen side')",
    )


_MODELS: dict[tuple[str, str], Any] = {}  # (path, device) → (model, metadata), per process


def _model(path: Path, device: str):
    from egbench_efficientgrasp.training import load_model

    key = (str(Path(path).resolve()), device)
    if key not in _MODELS:
        _MODELS[key] = load_model(path, device)
    return _MODELS[key]


class EfficientGraspContactGenerator:
    Config = EfficientGraspConfig
    requires = ("torch",)  # imported when the network is first used

    def __init__(self, config: EfficientGraspConfig | None = None):
        self.config = config or EfficientGraspConfig()
        self._features: dict[str, Any] = {}  # gripper content hash → (256,) feature

    @property
    def model_path(self) -> Path:
        return Path(self.config.checkpoint) if self.config.checkpoint else shipped_model_path()

    def gripper_feature(self, gripper: Gripper):
        """The model's gripper feature of this gripper (the workspace encoder's; UniGrasp's for a UniGrasp model),
        once per folder content hash."""
        import torch

        if gripper.content_hash not in self._features:
            model, _ = _model(self.model_path, self.config.device)
            if gripper.n_fingers > model.config.max_fingers:
                raise ConfigError(
                    f"efficientgrasp: {gripper.name} has {gripper.n_fingers} fingers; the model takes at most "
                    f"{model.config.max_fingers}"
                )
            with torch.no_grad():
                self._features[gripper.content_hash] = model.feature_of(gripper)
        return self._features[gripper.content_hash]

    def network_inputs(self, cloud: ObjectCloud, gripper: Gripper):
        """The network's inputs for this cloud and gripper: (1, M, 3) points centred in x and y, (1, M, 3) normals
        and the (1, D) gripper feature, on the configured device."""
        import torch

        from egbench_efficientgrasp.data import centre_xy

        device = self.config.device
        xyz = torch.as_tensor(centre_xy(cloud.points))[None].to(device)
        normals = torch.as_tensor(np.asarray(cloud.normals, np.float32))[None].to(device)
        return xyz, normals, self.gripper_feature(gripper)[None]

    def scores(self, cloud: ObjectCloud, gripper: Gripper, inputs=None):
        """The network's proposal for this cloud and gripper (``networks.Proposal``; indices into the cloud);
        ``inputs``: this cloud's ``network_inputs``, when they are at hand already."""
        import torch

        model, _ = _model(self.model_path, self.config.device)
        c = self.config
        k = (c.k1 or model.config.k1, c.k2 or model.config.k2, c.k3 or model.config.k3)
        xyz, normals, g = inputs if inputs is not None else self.network_inputs(cloud, gripper)
        with torch.inference_mode():
            return model.propose(xyz, normals, g, gripper.n_fingers, k=k)

    def input_cloud(self, cloud: ObjectCloud) -> ObjectCloud:
        """The cloud the network sees: the observed one, or with its mirror image (``complete: mirror``)."""
        return complete_cloud(cloud, self.config.complete)

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> Proposals:
        if len(cloud.points) < gripper.n_fingers:
            return Proposals()
        cloud = self.input_cloud(cloud)
        inputs = self.network_inputs(cloud, gripper)
        proposal = self.scores(cloud, gripper, inputs)
        # the stage-1 scores of every point the network saw, as probabilities, for the trial's recording
        stage1 = PointScores(
            np.asarray(cloud.points, float),
            proposal.point_logits[0].sigmoid().cpu().numpy().astype(float),
            "stage-1 score",
        )
        out = Proposals(point_scores=stage1)
        sets, scores = self.ranked_sets(cloud, gripper, proposal, rng, inputs)
        for index, score in zip(sets, scores, strict=True):
            out.append(ContactSet(points=cloud.points[index], normals=cloud.normals[index], score=float(score)))
        return out

    def feasible_sets(
        self, cloud: ObjectCloud, gripper: Gripper, proposal, rng: np.random.Generator, signature: bool = True
    ) -> np.ndarray:
        """The index sets (K, N) that ``feasible`` ranks: the network's beam, kept where the hand could span it, then
        ``candidates`` random feasible sets, each set once (where it first appears)."""
        from egbench.grasp.candidates import candidate_tuples, spannable

        c = self.config
        n = gripper.n_fingers
        points = np.asarray(cloud.points, float)
        beam, _ = finite_beam(proposal)
        # the random candidates pass these filters already
        tolerance = c.signature_tolerance if signature else None
        beam = spannable(points, beam.reshape(-1, n).astype(np.int64), gripper, c.min_separation, True, tolerance)
        if c.pool:
            # the stage-1 ranking (ties by index), the random sets drawn among its head
            logits = proposal.point_logits[0].cpu().numpy()
            head = np.argsort(-logits, kind="stable")[: c.pool]
            extra = head[candidate_tuples(points[head], gripper, rng, c.candidates, c.min_separation, True, tolerance)]
        else:
            extra = candidate_tuples(points, gripper, rng, c.candidates, c.min_separation, True, tolerance)
        return first_occurrences(np.concatenate([beam, extra.reshape(-1, n)]).astype(np.int64), len(points))

    def ranked_sets(self, cloud: ObjectCloud, gripper: Gripper, proposal, rng: np.random.Generator, inputs=None):
        """The ``top_k`` index sets (K, N) and their scores: the network's beam and (``feasible``) random feasible
        sets, kept when the hand could span them, ranked by ``rank`` (the network's last head, GQS or both) and
        thinned by ``diversity``. ``inputs``: the cloud's ``network_inputs``, when they are at hand already."""
        from egbench.grasp.candidates import signature_accept
        from egbench.grasp.metrics import cloud_frame, gqs, top_gqs

        c = self.config
        n = gripper.n_fingers
        points = np.asarray(cloud.points, float)
        if not c.feasible or n < 2:
            beam, beam_scores = finite_beam(proposal)
            return beam[: c.top_k], beam_scores[: c.top_k]
        # GQS alone orders the sets under ``rank: gqs``: the workspace signature is then checked only for the sets
        # that can reach the top (``signature_accept``), not for every candidate
        by_gqs = c.rank == "gqs"
        sets = self.feasible_sets(cloud, gripper, proposal, rng, signature=not by_gqs)
        if len(sets) == 0:
            return sets, np.zeros(0)
        centre, scale = cloud_frame(points)
        set_points, set_normals = points[sets], np.asarray(cloud.normals, float)[sets]
        if by_gqs:
            # The network's scores of the sets are not needed, and only the sets that can reach the top are scored
            # in full (``top_gqs``: the same order and scores as filtering and scoring all). With ``diversity`` the
            # head of the order is walked, a longer one while too few sets survive.
            accept = signature_accept(points, sets, gripper, c.signature_tolerance)
            head = c.top_k
            while True:
                order, quality = top_gqs(set_points, set_normals, centre, scale, head, accept)
                kept = diverse_head(points, sets[order], c.diversity, c.top_k)
                if len(kept) == c.top_k or len(order) < head:
                    return sets[order[kept]], quality[kept]
                head *= 4
        import torch

        model, _ = _model(self.model_path, self.config.device)
        xyz, normals, g = inputs if inputs is not None else self.network_inputs(cloud, gripper)
        with torch.inference_mode():
            h = proposal.features if proposal.features is not None else model.features(xyz, normals, g)[0]
            net = model.score_sets(min(n, 3), h, xyz, normals, g, torch.as_tensor(sets)[None].to(self.config.device))
        net = net[0].cpu().numpy().astype(float)
        quality = gqs(set_points, set_normals, centre, scale)

        def z(v: np.ndarray) -> np.ndarray:
            return (v - v.mean()) / (v.std() + 1e-9)

        key = {"network": net, "blend": z(net) + z(quality)}[c.rank]
        order = np.argsort(-key, kind="stable")
        kept = diverse_head(points, sets[order], c.diversity, c.top_k)
        return sets[order[kept]], key[order[kept]]


def finite_beam(proposal) -> tuple[np.ndarray, np.ndarray]:
    """The last stage's beam of the first cloud, index sets (K, N) and scores, without the masked (−inf) entries."""
    beam = proposal.sets[-1][0].cpu().numpy()
    scores = proposal.scores[-1][0].cpu().numpy()
    finite = np.isfinite(scores)
    return beam[finite], scores[finite]


def first_occurrences(sets: np.ndarray, n_points: int) -> np.ndarray:
    """The index sets (K, N) without repeats (the same members in any order), each where it first appears."""
    if len(sets) == 0:
        return sets
    members = np.sort(sets, axis=1)
    if n_points ** sets.shape[1] < 2**62:
        # one integer per set (its sorted members as digits base n_points): a 1-D unique instead of a row-wise one
        key = np.zeros(len(sets), dtype=np.int64)
        for column in members.T:
            key = key * n_points + column
        _, first = np.unique(key, return_index=True)
    else:
        _, first = np.unique(members, axis=0, return_index=True)
    return sets[np.sort(first)]


def diverse_head(points: np.ndarray, ranked: np.ndarray, diversity: float, top_k: int) -> list[int]:
    """Positions of the first ``top_k`` of the ranked index sets (K, N) that keep ``diversity`` (m): a set whose
    every member lies closer than it to a member of an already kept set is dropped; 0 keeps the first ``top_k``."""
    if diversity <= 0:
        return list(range(min(top_k, len(ranked))))
    kept: list[int] = []
    for i, members in enumerate(ranked):
        if kept:
            mine = points[members]  # (N, 3)
            others = points[ranked[kept]]  # (C, N, 3)
            d = np.linalg.norm(mine[None, :, None] - others[:, None], axis=-1).min(-1).max(-1)
            if (d < diversity).any():
                continue
        kept.append(i)
        if len(kept) == top_k:
            break
    return kept
