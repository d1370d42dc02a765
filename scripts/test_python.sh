#!/usr/bin/env bash
# The Python package's tests: a virtualenv (default $CARGO_TARGET_DIR/pyvenv or target/pyvenv, or
# the directory given as $1), the README's `pip install ./python` (a maturin release build in the
# workspace's target dir, so a warm target dir rebuilds only the changed crates), pytest and Ray,
# then python/tests. The comparisons with the CLI use $GPSYM_BIN, else target/{release,debug}/gpsym,
# built here (dev profile) when absent. The real-data tests read ../shared (or $GPSYM_SHARED).
#
# torch is installed and its tests are required: PyPI's Linux wheel pulls the CUDA libraries
# (≈ 5.6 GB in the virtualenv, ≈ 80 s to install here); GPSYM_TEST_TORCH=0 leaves it out, and
# the torch tests are then skipped.
#
# GPSYM_PYTHON_STEPS picks the steps, in this order (default: all three): `deps` (the virtualenv,
# pytest, numpy, Ray, torch: network-bound, so scripts/test.sh runs it beside the Rust build),
# `wheel` (the wheel, built and installed) and `pytest`.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${1:-${CARGO_TARGET_DIR:-target}/pyvenv}"
[ $# -gt 0 ] && shift  # the rest goes to pytest
PY="${PYTHON:-python3}"
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
PIP=("$VENV/bin/python" -m pip -q --disable-pip-version-check)
STEPS=" ${GPSYM_PYTHON_STEPS:-deps wheel pytest} "
for s in $STEPS; do
    case $s in deps|wheel|pytest) ;; *) echo "error: GPSYM_PYTHON_STEPS: unknown step '$s' (deps, wheel, pytest)" >&2; exit 2 ;; esac
done
REQUIRE="ray"
[ "${GPSYM_TEST_TORCH:-1}" = 1 ] && REQUIRE="ray,torch"
if [[ $STEPS == *" deps "* ]]; then
    t0=$(date +%s)
    echo "installing pytest, numpy, ray into $VENV ($("$VENV/bin/python" --version))" >&2
    "${PIP[@]}" install pytest numpy "ray>=2.9"
    echo "pytest, numpy, ray: $(( $(date +%s) - t0 )) s" >&2
    if [ "${GPSYM_TEST_TORCH:-1}" = 1 ]; then
        t0=$(date +%s)
        "${PIP[@]}" install --no-cache-dir torch  # no 2.8 GB copy of the wheels in pip's cache
        echo "torch: $(( $(date +%s) - t0 )) s" >&2
    fi
fi
if [[ $STEPS == *" wheel "* ]]; then
    t0=$(date +%s)
    echo "building and installing the wheel (pip install ./python)" >&2
    "${PIP[@]}" install --force-reinstall --no-deps ./python
    echo "wheel build + install: $(( $(date +%s) - t0 )) s" >&2
fi
[[ $STEPS == *" pytest "* ]] || exit 0
TARGET="${CARGO_TARGET_DIR:-target}"
if [ -z "${GPSYM_BIN:-}" ] && [ ! -x "$TARGET/release/gpsym" ] && [ ! -x "$TARGET/debug/gpsym" ]; then
    cargo build --bin gpsym
fi
export GPSYM_TEST_REQUIRE="$REQUIRE"
exec "$VENV/bin/python" -m pytest -q --durations=5 python/tests "$@"
