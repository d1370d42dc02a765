"""A(M)GPD written once for any array library with an einsum (numpy, torch): the shared math
of :class:`gpsym.torch.AMGPDLoss` and its numpy twin :func:`gp_distance`, both checked against
the Rust metric (python/tests/test_torch_loss.py).

Same definition as the Rust ``gpsym::metric::agpd`` / ``mgpd``: every ground-truth-posed
primitive looks for the nearest predicted primitive of its own group (minimum over all k);
AGPD averages over each group then over groups, MGPD takes the maxima.
"""

from __future__ import annotations

from typing import Any, Sequence


class _NumpyOps:
    import numpy as np

    einsum = staticmethod(np.einsum)
    stack = staticmethod(lambda xs, dim: _NumpyOps.np.stack(xs, axis=dim))
    norm = staticmethod(lambda x: _NumpyOps.np.linalg.norm(x, axis=-1))
    amin = staticmethod(lambda x, dim: x.min(axis=dim))
    amax = staticmethod(lambda x, dim: x.max(axis=dim))
    mean = staticmethod(lambda x, dim: x.mean(axis=dim))


def gp_distance_with(ops: Any, groups: Sequence[Any], metric: str, R_pred, t_pred, R_gt, t_gt):
    """A(M)GPD of B pose pairs ((B, 3, 3) rotations, (B, 3) translations) on ``groups`` (each a
    (k, 3) array of model points) with the array operations ``ops``; returns (B,)."""
    if metric not in ("AGPD", "MGPD"):
        raise ValueError(f"metric {metric!r}: expected 'AGPD' or 'MGPD'")
    per_group = []
    for g in groups:
        if g.shape[0] == 0:
            continue
        gt = ops.einsum("bij,kj->bki", R_gt, g) + t_gt[:, None, :]
        pred = ops.einsum("bij,kj->bki", R_pred, g) + t_pred[:, None, :]
        # (B, k_gt, k_pred): each GT primitive to every predicted one of its group.
        d = ops.norm(gt[:, :, None, :] - pred[:, None, :, :])
        nearest = ops.amin(d, -1)
        per_group.append(ops.mean(nearest, -1) if metric == "AGPD" else ops.amax(nearest, -1))
    if not per_group:
        return 0.0 * t_gt[:, 0]
    stacked = ops.stack(per_group, -1)
    return ops.mean(stacked, -1) if metric == "AGPD" else ops.amax(stacked, -1)


def gp_distance(groups: Sequence[Any], metric: str, R_pred, t_pred, R_gt, t_gt):
    """:func:`gp_distance_with` on numpy arrays (float64)."""
    import numpy as np

    f = lambda x: np.asarray(x, dtype=np.float64)  # noqa: E731
    return gp_distance_with(
        _NumpyOps, [f(g) for g in groups], metric, f(R_pred), f(t_pred), f(R_gt), f(t_gt)
    )
