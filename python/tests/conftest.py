"""Shared fixtures of the gpsym Python tests.

- ``repo``: the repository root; ``shared``: the shared data (``$GPSYM_SHARED`` or ../shared),
  which the real-data tests need and never skip without;
- ``gpsym_bin``: the CLI (``$GPSYM_BIN``, else target/{release,debug}/gpsym), for the
  tests that compare the package with the CLI;
- ``require(module)``: imports an optional dependency; skips without it unless the module is
  named in ``$GPSYM_TEST_REQUIRE`` (comma-separated; scripts/test_python.sh sets it for what it
  installed), where a missing module fails.
"""

import importlib
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def shared() -> Path:
    rel = os.environ.get("GPSYM_SHARED", "../shared")
    d = (REPO / rel).resolve()
    assert (d / "data").is_dir(), f"shared data not found at {d} (GPSYM_SHARED = {rel!r})"
    return d


@pytest.fixture(scope="session")
def gpsym_bin() -> Path:
    env = os.environ.get("GPSYM_BIN")
    candidates = [Path(env)] if env else []
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    candidates += [target / "release" / "gpsym", target / "debug" / "gpsym"]
    for c in candidates:
        if c.is_file():
            return c
    raise AssertionError(f"gpsym CLI not found (tried {candidates}); set GPSYM_BIN")


def run_cli(gpsym_bin, *args, cwd=REPO):
    return subprocess.run([str(gpsym_bin), *map(str, args)], cwd=cwd, capture_output=True, text=True)


def require(name: str):
    required = {s.strip() for s in os.environ.get("GPSYM_TEST_REQUIRE", "").split(",")}
    if name in required:
        return importlib.import_module(name)
    return pytest.importorskip(name)
