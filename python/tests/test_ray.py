"""python/examples/ray_annotate.py on a local Ray with 2 workers equals the single-process run
and the CLI's --jsonl lines, on generated meshes plus a broken one."""

import json
import subprocess
import sys

import numpy as np

import gpsym
from conftest import REPO, require, run_cli
from test_api import write_ply_double

SCRIPT = REPO / "python/examples/ray_annotate.py"


def prism(n, r, h):
    a = 2 * np.pi * np.arange(n) / n
    ring = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    v = np.concatenate([np.c_[ring, np.full(n, -h / 2)], np.c_[ring, np.full(n, h / 2)], [[0, 0, -h / 2], [0, 0, h / 2]]])
    f = []
    for k in range(n):
        k1 = (k + 1) % n
        f += [[k, k1, n + k1], [k, n + k1, n + k], [2 * n, k1, k], [2 * n + 1, n + k, n + k1]]
    return v, np.array(f)


def generated_collection(d, n):
    d.mkdir()
    for i in range(n):
        v, f = prism(3 + i % 6, 10.0 + i, 15.0 + 2 * (i % 4))
        if i % 3 == 1:  # a pyramid-like taper: squash the top ring
            v[len(v) // 2 - 1 : -2] *= [0.5, 0.5, 1.0]
        write_ply_double(d / f"obj_{i + 1:06d}.ply", v, f)
    (d / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")
    return d


def lines(path):
    out = {}
    for line in path.read_text().splitlines():
        d = json.loads(line)
        d.pop("timings_ms", None)
        assert d["source"] not in out
        out[d["source"]] = d
    return out


def test_ray_two_workers_equal_single_process_and_cli(tmp_path, gpsym_bin):
    require("ray")
    meshes = generated_collection(tmp_path / "meshes", 30)
    run = lambda *extra: subprocess.run(  # noqa: E731
        [sys.executable, str(SCRIPT), str(meshes), *extra], capture_output=True, text=True, timeout=900
    )
    ray_run = run("--out", str(tmp_path / "ray"), "--num-cpus", "2")
    assert ray_run.returncode == 1, ray_run.stderr  # the broken mesh
    local = run("--out", str(tmp_path / "local"), "--no-ray")
    assert local.returncode == 1, local.stderr
    ray_lines, local_lines = lines(tmp_path / "ray/analyze.jsonl"), lines(tmp_path / "local/analyze.jsonl")
    assert len(ray_lines) == 31
    assert ray_lines == local_lines
    assert "error" in ray_lines[str(meshes / "broken.ply")]
    cli = run_cli(gpsym_bin, "analyze", meshes, "--jsonl", tmp_path / "cli.jsonl")
    assert cli.returncode == 1, cli.stderr
    assert lines(tmp_path / "cli.jsonl") == ray_lines
    mi_ray = json.loads((tmp_path / "ray/models_info.json").read_text())
    assert mi_ray == json.loads((tmp_path / "local/models_info.json").read_text())
    assert len(mi_ray) == 30
    good = [p for p in gpsym.find_meshes(str(meshes)) if not p.endswith("broken.ply")]
    assert mi_ray == gpsym.models_info(good)
