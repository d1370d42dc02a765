"""The A(M)GPD loss (numpy twin, and the torch module where torch is installed) against the Rust
metric on random poses, and the torch gradients against finite differences."""

import numpy as np
import pytest

import gpsym
from gpsym._gpdist import gp_distance
from conftest import require
from test_api import random_rotations

ASSETS = ["cube.ply", "square_pyramid.ply", "cone.ply", "cylinder.ply", "asymmetric.ply"]


def random_poses(seed, n, scale):
    rng = np.random.default_rng(seed)
    return (
        random_rotations(rng, n),
        rng.normal(size=(n, 3)) * scale,
        random_rotations(rng, n),
        rng.normal(size=(n, 3)) * scale,
    )


@pytest.mark.parametrize("asset", ASSETS)
def test_numpy_gp_distance_matches_rust_amgpd(repo, asset):
    a = gpsym.Analysis.from_file(repo / "assets" / asset)
    poses = random_poses(3, 64, a.diameter / 4)
    rust = gpsym.amgpd(a, *poses)
    mine = gp_distance(a.gp_groups, a.gp_metric, *poses)
    np.testing.assert_allclose(mine, rust, rtol=1e-5, atol=1e-5 * a.diameter)


def test_tless_cat2_object_matches_rust_mgpd(shared):
    a = gpsym.Analysis.from_file(shared / "data/tless/models/obj_000027.ply")
    assert a.gp_metric == "MGPD"
    poses = random_poses(5, 64, 50.0)
    np.testing.assert_allclose(
        gp_distance(a.gp_groups, "MGPD", *poses), gpsym.mgpd(a, *poses), rtol=1e-5, atol=1e-6
    )


@pytest.mark.parametrize("asset", ASSETS)
def test_torch_loss_matches_rust_amgpd(repo, asset):
    torch = require("torch")
    from gpsym.torch import AMGPDLoss

    a = gpsym.Analysis.from_file(repo / "assets" / asset)
    poses = random_poses(7, 64, a.diameter / 4)
    loss = AMGPDLoss.from_analysis(a, reduction="none")
    for dtype, rtol in ((torch.float64, 1e-9), (torch.float32, 1e-5)):
        got = loss(*(torch.as_tensor(p, dtype=dtype) for p in poses))
        np.testing.assert_allclose(got.double().numpy(), gpsym.amgpd(a, *poses), rtol=rtol, atol=rtol * a.diameter)
    mean = AMGPDLoss.from_analysis(a)(*(torch.as_tensor(p) for p in poses))
    np.testing.assert_allclose(float(mean), gpsym.amgpd(a, *poses).mean(), rtol=1e-9)


@pytest.mark.parametrize("asset", ["cube.ply", "square_pyramid.ply"])
def test_torch_loss_gradients_match_finite_differences(repo, asset):
    torch = require("torch")
    from gpsym.torch import AMGPDLoss

    a = gpsym.Analysis.from_file(repo / "assets" / asset)
    loss = AMGPDLoss.from_analysis(a, reduction="none")
    R_p, t_p, R_g, t_g = (torch.as_tensor(p, dtype=torch.float64) for p in random_poses(11, 4, 5.0))
    R_p.requires_grad_(True)
    t_p.requires_grad_(True)
    assert torch.autograd.gradcheck(lambda R, t: loss(R, t, R_g, t_g), (R_p, t_p), eps=1e-6, atol=1e-5)
