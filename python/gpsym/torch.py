"""PyTorch losses on gpsym's grouped primitives (torch is an optional dependency:
``pip install torch``).

Entry point: :class:`AMGPDLoss`, the object's own A(M)GPD (AGPD, or MGPD for category 2) as a
differentiable ``torch.nn.Module``, built from a :class:`gpsym.Analysis` or from GP groups.
It matches the Rust metric (``gpsym.amgpd``) to 1e-5 and its gradients match finite differences
(python/tests/test_torch_loss.py).
"""

from __future__ import annotations

from typing import Any, Sequence

import torch

from ._gpdist import gp_distance_with

__all__ = ["AMGPDLoss"]


class _TorchOps:
    einsum = staticmethod(torch.einsum)
    stack = staticmethod(lambda xs, dim: torch.stack(xs, dim=dim))
    # vector_norm's gradient at 0 is 0 (an exactly matched primitive), not NaN.
    norm = staticmethod(lambda x: torch.linalg.vector_norm(x, dim=-1))
    amin = staticmethod(lambda x, dim: torch.amin(x, dim=dim))
    amax = staticmethod(lambda x, dim: torch.amax(x, dim=dim))
    mean = staticmethod(lambda x, dim: torch.mean(x, dim=dim))


class AMGPDLoss(torch.nn.Module):
    """A(M)GPD between predicted and ground-truth poses of one object.

    ``forward(R_pred, t_pred, R_gt, t_gt)`` takes (B, 3, 3) rotations and (B, 3) translations in
    the model unit (BOP convention x_cam = R x_model + t) and returns the mean over the batch
    (``reduction="mean"``), the sum, or the (B,) distances (``"none"``).
    """

    def __init__(self, groups: Sequence[Any], metric: str = "AGPD", reduction: str = "mean") -> None:
        super().__init__()
        if metric not in ("AGPD", "MGPD"):
            raise ValueError(f"metric {metric!r}: expected 'AGPD' or 'MGPD'")
        if reduction not in ("mean", "sum", "none"):
            raise ValueError(f"reduction {reduction!r}: expected 'mean', 'sum' or 'none'")
        self.metric = metric
        self.reduction = reduction
        self.n_groups = len(groups)
        for i, g in enumerate(groups):
            t = torch.as_tensor(g, dtype=torch.float64).reshape(-1, 3)
            self.register_buffer(f"group_{i}", t)

    @classmethod
    def from_analysis(cls, analysis: Any, reduction: str = "mean") -> "AMGPDLoss":
        """The loss on an analysis's grouped primitives, with the metric it names."""
        return cls(analysis.gp_groups, metric=analysis.gp_metric, reduction=reduction)

    def groups(self):
        """The GP groups as tensors (k, 3)."""
        return [getattr(self, f"group_{i}") for i in range(self.n_groups)]

    def forward(self, R_pred: torch.Tensor, t_pred: torch.Tensor, R_gt: torch.Tensor, t_gt: torch.Tensor) -> torch.Tensor:
        groups = [g.to(dtype=R_pred.dtype, device=R_pred.device) for g in self.groups()]
        d = gp_distance_with(_TorchOps, groups, self.metric, R_pred, t_pred, R_gt, t_gt)
        if self.reduction == "mean":
            return d.mean()
        if self.reduction == "sum":
            return d.sum()
        return d
