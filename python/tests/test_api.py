"""The gpsym package against the CLI and against independent numpy computations."""

import json
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import gpsym
from conftest import run_cli


def strip_timings(d):
    d = dict(d)
    d.pop("timings_ms", None)
    return d


def random_rotations(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        1,
    )


def test_readme_one_liner_cube_is_category_5(repo):
    assert gpsym.analyze(str(repo / "assets/cube.ply"))["category"] == 5


def test_analyze_dict_equals_cli_json_on_tless(shared, gpsym_bin, tmp_path):
    models = shared / "data/tless/models"
    out = tmp_path / "cli.json"
    r = run_cli(gpsym_bin, "analyze", models, "--json", out)
    assert r.returncode == 0, r.stderr
    cli = json.loads(out.read_text())
    assert len(cli) == 30
    files = gpsym.find_meshes(str(models))
    assert files == [c["source"] for c in cli]
    for c, f in zip(cli, files):
        assert strip_timings(gpsym.analyze(f)) == strip_timings(c), f


def write_ply_double(path: Path, v, f):
    head = (
        f"ply\nformat ascii 1.0\nelement vertex {len(v)}\nproperty double x\nproperty double y\n"
        f"property double z\nelement face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    body = "".join(f"{a!r} {b!r} {c!r}\n" for a, b, c in v.tolist())
    body += "".join(f"3 {a} {b} {c}\n" for a, b, c in f.tolist())
    path.write_text(head + body)


def box(a, b, c):
    v = np.array([[x, y, z] for x in (-a, a) for y in (-b, b) for z in (-c, c)], dtype=float)
    f = np.array(
        [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
         [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]]
    )
    return v, f


def test_analyze_arrays_equals_analyze_of_the_same_file(tmp_path):
    v, f = box(10.0, 15.0, 20.0)
    p = tmp_path / "box.ply"
    write_ply_double(p, v, f)
    from_file = strip_timings(gpsym.analyze(str(p)))
    from_arrays = strip_timings(gpsym.analyze_arrays(v, f, source=str(p)))
    assert from_arrays == from_file
    assert from_file["category"] == 5  # a generic box: three two-fold axes (D2), not the cube


def test_analysis_typed_access_on_the_cube(repo):
    a = gpsym.Analysis.from_file(repo / "assets/cube.ply")
    assert a.category == 5 and a.gp_metric == "AGPD"
    g = a.rotation_group
    assert g.shape == (24, 3, 3)
    np.testing.assert_allclose(g[0], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", g, g), np.broadcast_to(np.eye(3), g.shape), atol=1e-9)
    assert all(x.ndim == 2 and x.shape[1] == 3 for x in a.gp_groups)
    assert len(a.gp_groups) == len(a.to_dict()["gp"]["groups"])
    assert len(a.bop["symmetries_discrete"]) == 23
    assert len(a.symmetries) == 13  # 3 four-fold, 4 three-fold, 6 two-fold axis lines
    assert a.rotation_center.shape == (3,)


def test_models_info_equals_cli(repo, gpsym_bin, tmp_path):
    out = tmp_path / "mi.json"
    r = run_cli(gpsym_bin, "analyze", "assets", "--models-info", out)
    assert r.returncode == 0, r.stderr
    assert gpsym.models_info(str(repo / "assets")) == json.loads(out.read_text())


def test_validate_dict_equals_cli(repo, gpsym_bin, tmp_path):
    out = tmp_path / "v.json"
    r = run_cli(gpsym_bin, "validate", "assets/square_pyramid.ply", "--samples", "20000", "--json", out)
    assert r.returncode == 0, r.stderr
    (cli,) = json.loads(out.read_text())
    mine = gpsym.validate("assets/square_pyramid.ply", samples=20000)
    assert strip_timings(mine) == strip_timings(cli)
    a = gpsym.Analysis.from_file("assets/square_pyramid.ply")
    assert strip_timings(gpsym.validate(a, samples=20000, metric="adds"))["metric"] == "ADD-S"
    assert gpsym.validate(a, samples=20000, metric="gsd")["metric"] == "GSD"
    # The certified loss, as `validate --metric certified`: the pyramid's own MGPD holds.
    r = run_cli(gpsym_bin, "validate", "assets/square_pyramid.ply", "--samples", "20000", "--metric", "certified", "--json", out)
    assert r.returncode == 0, r.stderr
    (cli,) = json.loads(out.read_text())
    mine = gpsym.validate(a, samples=20000, metric="certified")
    assert strip_timings(mine) == strip_timings(cli)
    assert mine["certificate"]["metric"] == "MGPD" and mine["certificate"]["valid"], mine["certificate"]


def test_validate_refuses_a_coarse_sample_set_like_the_cli(gpsym_bin):
    # 5000 samples cannot tell the pyramid's 90° symmetries apart: the CLI refuses them.
    r = run_cli(gpsym_bin, "validate", "assets/square_pyramid.ply", "--samples", "5000")
    assert r.returncode == 2
    with pytest.raises(gpsym.InvalidOptionError) as e:
        gpsym.validate("assets/square_pyramid.ply", samples=5000)
    assert str(e.value) in r.stderr, (str(e.value), r.stderr)
    assert gpsym.validate("assets/square_pyramid.ply", samples=5000, allow_coarse=True)["samples"] == 5000


def gp_numpy(groups, metric, R_est, t_est, R_gt, t_gt):
    out = []
    for Re, te, Rg, tg in zip(R_est, t_est, R_gt, t_gt):
        per = []
        for g in groups:
            gt = g @ Rg.T + tg
            pr = g @ Re.T + te
            d = np.linalg.norm(gt[:, None] - pr[None], axis=-1).min(axis=1)
            per.append(d.mean() if metric == "AGPD" else d.max())
        out.append(np.mean(per) if metric == "AGPD" else np.max(per))
    return np.array(out)


@pytest.mark.parametrize("asset", ["cube.ply", "square_pyramid.ply", "cone.ply", "asymmetric.ply"])
def test_distances_equal_numpy_definitions(repo, asset):
    a = gpsym.Analysis.from_file(repo / "assets" / asset)
    rng = np.random.default_rng(1)
    n = 16
    R_est, R_gt = random_rotations(rng, n), random_rotations(rng, n)
    t_est, t_gt = rng.normal(size=(n, 3)) * 10, rng.normal(size=(n, 3)) * 10
    groups = a.gp_groups
    for name, metric in (("agpd", "AGPD"), ("mgpd", "MGPD"), ("amgpd", a.gp_metric)):
        got = getattr(gpsym, name)(a, R_est, t_est, R_gt, t_gt)
        np.testing.assert_allclose(got, gp_numpy(groups, metric, R_est, t_est, R_gt, t_gt), rtol=1e-9, atol=1e-9)
    idx = a.model_index(300)
    x = idx.points
    add_ref = [np.linalg.norm((x @ Re.T + te) - (x @ Rg.T + tg), axis=1).mean() for Re, te, Rg, tg in zip(R_est, t_est, R_gt, t_gt)]
    np.testing.assert_allclose(gpsym.add(idx, R_est, t_est, R_gt, t_gt), add_ref, rtol=1e-9)
    adds_ref = [
        np.linalg.norm((x @ Rg.T + tg)[:, None] - (x @ Re.T + te)[None], axis=-1).min(axis=1).mean()
        for Re, te, Rg, tg in zip(R_est, t_est, R_gt, t_gt)
    ]
    np.testing.assert_allclose(gpsym.adds(idx, R_est, t_est, R_gt, t_gt), adds_ref, rtol=1e-9)
    # The index is reusable and equals passing the points.
    np.testing.assert_allclose(gpsym.adds(x, R_est, t_est, R_gt, t_gt), adds_ref, rtol=1e-9)
    syms = [np.eye(4)] + [np.array(m).reshape(4, 4) for m in a.bop.get("symmetries_discrete", [])]
    if not a.bop.get("symmetries_continuous"):
        mssd_ref = [
            min(np.linalg.norm((x @ Re.T + te) - ((x @ S[:3, :3].T + S[:3, 3]) @ Rg.T + tg), axis=1).max() for S in syms)
            for Re, te, Rg, tg in zip(R_est, t_est, R_gt, t_gt)
        ]
        np.testing.assert_allclose(gpsym.mssd(a, R_est, t_est, R_gt, t_gt, index=idx), mssd_ref, rtol=1e-9)


def test_symmetric_poses_have_zero_amgpd_and_single_poses_broadcast(repo):
    a = gpsym.Analysis.from_file(repo / "assets/cube.ply")
    g = a.rotation_group
    c = a.rotation_center
    t_est = c - g @ c  # rotation about the centre
    d = gpsym.amgpd(a, g, t_est, np.eye(3), np.zeros(3))
    assert d.shape == (24,)
    assert np.all(d < 1e-3 * a.diameter)  # the group found is verified to ~1e-4 of the size
    assert gpsym.mssd(a, g, t_est, np.eye(3), np.zeros(3)).max() < 1e-3 * a.diameter
    one = gpsym.agpd(a, np.eye(3), [1.0, 0, 0], np.eye(3), np.zeros(3))
    np.testing.assert_allclose(one, [1.0], rtol=1e-12)


def test_threads_run_analyses_concurrently_with_identical_results(repo):
    paths = [str(repo / "assets" / n) for n in ("cube.ply", "cone.ply", "square_pyramid.ply")] * 2
    with ThreadPoolExecutor(3) as ex:
        got = list(ex.map(lambda p: strip_timings(gpsym.analyze(p)), paths))
    assert got[:3] == got[3:]


def test_bad_inputs_raise_the_cli_errors(repo, gpsym_bin, tmp_path):
    broken = tmp_path / "broken.ply"
    broken.write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    for p in (broken, tmp_path / "missing.ply", tmp_path / "mesh.stl"):
        if p.suffix == ".stl":
            p.write_text("solid x\n")
        with pytest.raises(gpsym.MeshError) as e:
            gpsym.analyze(str(p))
        cli = run_cli(gpsym_bin, "analyze", p)
        assert cli.returncode == 2
        assert str(e.value) in cli.stderr, (str(e.value), cli.stderr)
        assert str(p) in str(e.value)
    with pytest.raises(gpsym.FileError):
        gpsym.models_info(str(tmp_path / "no_such_dir"))
    with pytest.raises(gpsym.MeshError, match="vertex"):
        gpsym.analyze_arrays(np.zeros((3, 3)) + np.eye(3), [[0, 1, 7]])
    with pytest.raises(gpsym.MeshError, match="non-finite"):
        gpsym.analyze_arrays([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]], [[0, 1, 2]])
    with pytest.raises(gpsym.InvalidOptionError, match="unit"):
        gpsym.analyze(str(repo / "assets/cube.ply"), unit="furlong")
    # The CLI's units reach the report: the same cube read in inches is 25.4× larger in BOP's mm.
    in_mm = gpsym.analyze(str(repo / "assets/cube.ply"), unit="mm", certify=False)
    in_in = gpsym.analyze(str(repo / "assets/cube.ply"), unit="in", certify=False)
    assert (in_in["unit"], in_in["unit_guessed"]) == ("in", False)
    assert "certificate" not in in_in
    assert in_in["diameter"] == pytest.approx(in_mm["diameter"])  # mesh units, unchanged
    (info_mm,) = gpsym.models_info(str(repo / "assets/cube.ply"), unit="mm").values()
    (info_in,) = gpsym.models_info(str(repo / "assets/cube.ply"), unit="in").values()
    assert info_in["diameter"] == pytest.approx(25.4 * info_mm["diameter"])
    a = gpsym.Analysis.from_file(repo / "assets/cube.ply")
    with pytest.raises(gpsym.InvalidOptionError, match="not a rotation"):
        gpsym.agpd(a, 2 * np.eye(3), np.zeros(3), np.eye(3), np.zeros(3))
    with pytest.raises(gpsym.InvalidOptionError, match="shape"):
        gpsym.adds(a, np.eye(3), np.zeros(2), np.eye(3), np.zeros(3))
    with pytest.raises(gpsym.InvalidOptionError, match="metric"):
        gpsym.validate(a, metric="l2")
    assert issubclass(gpsym.MeshError, gpsym.GpsymError)


def test_analyze_explain_equals_cli_explain(shared, gpsym_bin, tmp_path):
    # `gpsym analyze --explain`'s evidence (docs/report-schema.md), with the CLI's values.
    mesh = shared / "data/tless/models/obj_000028.ply"
    out = tmp_path / "cli.json"
    r = run_cli(gpsym_bin, "analyze", mesh, "--explain", "--json", out)
    assert r.returncode == 0, r.stderr
    cli = json.loads(out.read_text())
    py = gpsym.analyze(mesh, explain=True)
    assert strip_timings(py) == strip_timings(cli)
    assert py["near_symmetries"] and py["symmetry_evidence"][0]["accepted"]
    assert "near_symmetries" not in gpsym.analyze(mesh)
