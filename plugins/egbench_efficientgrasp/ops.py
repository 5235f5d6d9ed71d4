"""Point-cloud operations of PointNet++ in plain PyTorch (no custom CUDA ops): farthest point sampling, ball
query, grouping and inverse-distance interpolation. The same code runs on CPU and on a GPU.

Every function is deterministic: sampling starts from the point farthest from the cloud's centroid, and ties are
broken by index, so a view's indices are a function of its points alone (and of no random state). Because they
depend only on distances, they are unchanged by a rotation or translation of the cloud, so they can be computed
once per view and reused under rigid augmentation.
"""

from __future__ import annotations

import numpy as np
import torch


def gather(points: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """(B, M, C) gathered by (B, ...) indices → (B, ..., C)."""
    B = points.shape[0]
    flat = index.reshape(B, -1)
    out = torch.gather(points, 1, flat.unsqueeze(-1).expand(-1, -1, points.shape[-1]))
    return out.reshape(*index.shape, points.shape[-1])


def farthest_point_sampling(xyz: torch.Tensor, count: int) -> torch.Tensor:
    """(B, M, 3) → (B, count) indices, greedy farthest point sampling from the point farthest from the centroid."""
    B, M, _ = xyz.shape
    count = min(count, M)
    farthest = ((xyz - xyz.mean(dim=1, keepdim=True)) ** 2).sum(-1).argmax(dim=1)
    if xyz.device.type == "cpu":
        # one cloud at a time by egbench's sampling (compiled where numba is installed): the same arithmetic, a
        # fraction of torch's overhead per step
        from egbench.grasp.pointcloud import farthest_points_from

        points = xyz.detach().numpy()
        chosen = [farthest_points_from(points[b], count, int(farthest[b])) for b in range(B)]
        return torch.as_tensor(np.stack(chosen)).reshape(B, count)
    return farthest_point_sampling_batched(xyz, count, farthest)


def farthest_point_sampling_batched(xyz: torch.Tensor, count: int, farthest: torch.Tensor) -> torch.Tensor:
    """``farthest_point_sampling`` from the (B,) start indices, the batch at once in torch (for a GPU)."""
    B, M, _ = xyz.shape
    index = torch.zeros(B, count, dtype=torch.long, device=xyz.device)
    batch = torch.arange(B, device=xyz.device)
    nearest = torch.full((B, M), float("inf"), device=xyz.device, dtype=xyz.dtype)
    for i in range(count):
        index[:, i] = farthest
        d = ((xyz - xyz[batch, farthest].unsqueeze(1)) ** 2).sum(-1)
        nearest = torch.minimum(nearest, d)
        farthest = nearest.argmax(dim=1)
    return index


def ball_query(xyz: torch.Tensor, centres: torch.Tensor, radius: float, nsample: int) -> torch.Tensor:
    """Indices (B, S, nsample) of the first ``nsample`` points (by index) of ``xyz`` (B, M, 3) within ``radius`` of
    each centre (B, S, 3); short balls repeat their first member (each centre is itself in its ball)."""
    M = xyz.shape[1]
    d2 = torch.cdist(centres, xyz) ** 2
    index = torch.arange(M, device=xyz.device).expand(d2.shape).clone()
    index[d2 > radius**2] = M
    nsample = min(nsample, M)
    index = index.topk(nsample, dim=-1, largest=False, sorted=True).values
    first = index[..., :1].expand_as(index)
    return torch.where(index == M, first, index)


def three_nn(unknown: torch.Tensor, known: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The 3 nearest ``known`` (B, S, 3) points of each ``unknown`` (B, M, 3) point and their inverse-distance
    weights, each (B, M, 3)."""
    k = min(3, known.shape[1])
    d, index = torch.cdist(unknown, known).topk(k, dim=-1, largest=False)
    weight = 1.0 / (d**2 + 1e-8)
    return index, weight / weight.sum(dim=-1, keepdim=True)


def interpolate(features: torch.Tensor, index: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """(B, S, C) features at known points → (B, M, C) at unknown points, weighted by ``three_nn``."""
    return (gather(features, index) * weight.unsqueeze(-1)).sum(dim=2)
