"""The ``efficientgrasp`` contact generator: the PSSN on the observed cloud, conditioned on the gripper's
fingertip-workspace feature (computed once per gripper folder content hash and cached).

torch is imported when the generator is first used, not when the plugin is listed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from egbench.errors import ConfigError
from egbench.grasp.completion import COMPLETION_CHOICES, Completion, complete_cloud
from egbench.hands.gripper import Gripper
from egbench.interfaces import ContactSet, ObjectCloud, PointScores, Proposals

CHECKPOINT_DIR = Path(__file__).parent / "checkpoints"
SHIPPED = "small.pt"


def shipped_model_path() -> Path:
    return CHECKPOINT_DIR / SHIPPED


class EfficientGraspConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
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

    def scores(self, cloud: ObjectCloud, gripper: Gripper):
        """The network's proposal for this cloud and gripper (``networks.Proposal``; indices into the cloud)."""
        import torch

        from egbench_efficientgrasp.data import centre_xy

        model, _ = _model(self.model_path, self.config.device)
        c = self.config
        k = (c.k1 or model.config.k1, c.k2 or model.config.k2, c.k3 or model.config.k3)
        device = self.config.device
        xyz = torch.as_tensor(centre_xy(cloud.points))[None].to(device)
        normals = torch.as_tensor(np.asarray(cloud.normals, np.float32))[None].to(device)
        g = self.gripper_feature(gripper)[None]
        with torch.no_grad():
            return model.propose(xyz, normals, g, gripper.n_fingers, k=k)

    def input_cloud(self, cloud: ObjectCloud) -> ObjectCloud:
        """The cloud the network sees: the observed one, or with its mirror image (``complete: mirror``)."""
        return complete_cloud(cloud, self.config.complete)

    def propose(self, cloud: ObjectCloud, gripper: Gripper, rng: np.random.Generator) -> Proposals:
        if len(cloud.points) < gripper.n_fingers:
            return Proposals()
        cloud = self.input_cloud(cloud)
        proposal = self.scores(cloud, gripper)
        # the stage-1 scores of every point the network saw, as probabilities, for the trial's recording
        stage1 = PointScores(
            np.asarray(cloud.points, float),
            proposal.point_logits[0].sigmoid().cpu().numpy().astype(float),
            "stage-1 score",
        )
        out = Proposals(point_scores=stage1)
        sets, scores = self.ranked_sets(cloud, gripper, proposal, rng)
        for index, score in zip(sets, scores, strict=True):
            out.append(ContactSet(points=cloud.points[index], normals=cloud.normals[index], score=float(score)))
        return out

    def ranked_sets(self, cloud: ObjectCloud, gripper: Gripper, proposal, rng: np.random.Generator):
        """The ``top_k`` index sets (K, N) and their scores: the network's beam and (``feasible``) random feasible
        sets, each scored by the network's last head, kept when the hand could span them, ranked by ``rank`` and
        thinned by ``diversity``."""
        import torch

        from egbench.grasp.candidates import candidate_tuples, spannable
        from egbench.grasp.metrics import cloud_frame, gqs

        c = self.config
        n = gripper.n_fingers
        points = np.asarray(cloud.points, float)
        beam = proposal.sets[-1][0].cpu().numpy()
        beam_scores = proposal.scores[-1][0].cpu().numpy()
        beam = beam[np.isfinite(beam_scores)]
        if not c.feasible or n < 2:
            return beam[: c.top_k], beam_scores[np.isfinite(beam_scores)][: c.top_k]
        # the random candidates pass these filters already
        beam = spannable(
            points, beam.reshape(-1, n).astype(np.int64), gripper, c.min_separation, True, c.signature_tolerance
        )
        extra = candidate_tuples(points, gripper, rng, c.candidates, c.min_separation, True, c.signature_tolerance)
        sets = np.concatenate([beam, extra.reshape(-1, n)]).astype(np.int64)
        if len(sets):
            _, first = np.unique(np.sort(sets, axis=1), axis=0, return_index=True)
            sets = sets[np.sort(first)]
        if len(sets) == 0:
            return sets, np.zeros(0)
        model, _ = _model(self.model_path, self.config.device)
        device = self.config.device
        from egbench_efficientgrasp.data import centre_xy

        xyz = torch.as_tensor(centre_xy(points))[None].to(device)
        normals = torch.as_tensor(np.asarray(cloud.normals, np.float32))[None].to(device)
        g = self.gripper_feature(gripper)[None]
        with torch.no_grad():
            h = proposal.features if proposal.features is not None else model.features(xyz, normals, g)[0]
            net = model.score_sets(min(n, 3), h, xyz, normals, g, torch.as_tensor(sets)[None].to(device))
        net = net[0].cpu().numpy().astype(float)
        centre, scale = cloud_frame(points)
        quality = gqs(points[sets], np.asarray(cloud.normals, float)[sets], centre, scale)

        def z(v: np.ndarray) -> np.ndarray:
            return (v - v.mean()) / (v.std() + 1e-9)

        key = {"network": net, "gqs": quality, "blend": z(net) + z(quality)}[c.rank]
        order = np.argsort(-key, kind="stable")
        chosen: list[int] = []
        for i in order:
            if c.diversity > 0 and chosen:
                mine = points[sets[i]]  # (N, 3)
                others = points[sets[chosen]]  # (C, N, 3)
                d = np.linalg.norm(mine[None, :, None] - others[:, None], axis=-1).min(-1).max(-1)
                if (d < c.diversity).any():
                    continue
            chosen.append(int(i))
            if len(chosen) == c.top_k:
                break
        return sets[chosen], key[chosen]
