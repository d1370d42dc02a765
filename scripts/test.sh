#!/usr/bin/env bash
# The whole test suite on a fresh machine, every feature: what `.ci/run` runs and the README's
# test command.
#   1. `cargo fmt --check`;
#   2. every unit, integration and doc test of every feature (rerun, train, wgpu; Mesa's lavapipe,
#      a software Vulkan driver, is installed when no Vulkan driver is present), linted as it
#      builds: clippy -D warnings on every target of every feature (see "one build" below);
#   3. the examples and benches, built in the same profile to lint them;
#   4. the CLI checks on the real data, with the test build's binary;
#   5. the Python package: its wheel (linted), pytest with numpy, Ray and torch (installed beside
#      steps 1-4, from the start);
#   6. the default-feature binary (`cargo install --path .`), linted: the fallbacks compiled only
#      without a feature.
#
# One build: `cargo clippy` is `cargo check` with clippy-driver as the wrapper of the workspace's
# own crates, so a separate `cargo clippy --all-features` type-checks the whole dependency graph
# (rerun, burn, wgpu) a second time. Here the test build itself runs under clippy-driver
# (RUSTC_WORKSPACE_WRAPPER, and CLIPPY_ARGS as cargo-clippy passes `-D warnings`): the lints of
# `cargo clippy --all-features --all-targets -- -D warnings`, with the test build's dependencies.
# The real-data tests read ../shared (or $GPSYM_SHARED) and fail loudly when it is missing.
# Extra arguments go to `cargo test` (e.g. a test-name filter).
set -euo pipefail
cd "$(dirname "$0")/.."
export GPSYM_SHARED="${GPSYM_SHARED:-../shared}"
test -d "$GPSYM_SHARED/data" || { echo "error: shared data not found at $GPSYM_SHARED (set GPSYM_SHARED; see README, 'The real data')" >&2; exit 1; }
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
# Each step's header gives the wall-clock time and the seconds since the start, so a CI log
# shows where the time went.
T0=$(date +%s)
step() { printf '\n== %s (%s, +%d s)\n' "$1" "$(date -u +%H:%M:%S)" "$(( $(date +%s) - T0 ))"; }

if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    step "installing Mesa's lavapipe (software Vulkan) for the wgpu test"
    command -v apt-get >/dev/null || { echo "error: no Vulkan driver, and no apt-get to install Mesa's lavapipe (mesa-vulkan-drivers)" >&2; exit 1; }
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers
fi

# Cargo's target dir ($CARGO_TARGET_DIR, else target/): the build, the logs (ci/), the venv.
TARGET="${CARGO_TARGET_DIR:-target}"
CI_DIR="$TARGET/ci"
mkdir -p "$CI_DIR"
# The Python step's dependencies (pytest, numpy, Ray, torch: ≈ 2 min, mostly download) install
# beside the Rust build, at low priority, under a time limit of their own; the Python step waits
# for them. A run that stops early takes them down with it (timeout leads their process group).
py_deps_limit_s="${GPSYM_PYTHON_TIMEOUT_S:-1800}"
GPSYM_PYTHON_STEPS=deps nice -n 10 timeout -k 30 "$py_deps_limit_s" \
    scripts/test_python.sh > "$CI_DIR"/python-deps.log 2>&1 &
py_deps_pid=$!
trap 'kill "$py_deps_pid" 2>/dev/null || true' EXIT

step "cargo fmt --check"
cargo fmt --all --check

# A clean run gains nothing from incremental compilation of gpsym's crates (set it to 1 to keep
# it for repeated local runs).
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
# The lints of `cargo clippy -- -D warnings`, on what the test build compiles (see above).
export RUSTC_WORKSPACE_WRAPPER=clippy-driver
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"

step "cargo test --all-features (clippy -D warnings on every target it builds)"
cargo test --all-features "$@" 2>&1 | tee "$CI_DIR"/test.log

# The examples and benches are not built by `cargo test`; building them here with the same
# dependencies lints them (dev profile: no release build of the graph).
step "clippy -D warnings on the examples and benches (--all-features)"
cargo build --all-features --examples --benches

# One closing line for the whole run: the sum over every test binary and the doctests, then the
# Python tests (below).
rust_passed=$(awk '/^test result:/ { p += $4 } END { print p + 0 }' "$CI_DIR"/test.log)
rust_failed=$(awk '/^test result:/ { f += $6 } END { print f + 0 }' "$CI_DIR"/test.log)

# The test build's binary (same features and profile: `cargo run` would rebuild the dependency
# graph without the dev-dependencies' feature unification).
GPSYM="$TARGET/debug/gpsym"
step "CLI checks on the real data"
# T-LESS against BOP's annotations (exit 1 on any disagreement).
"$GPSYM" analyze "$GPSYM_SHARED/data/tless/models" --compare "$GPSYM_SHARED/data/tless/models/models_info.json"
# The loss validation on the bundled toy objects of every category, with a rerun recording.
"$GPSYM" validate assets --rrd "$CI_DIR"/assets.rrd
test -s "$CI_DIR"/assets.rrd || { echo "error: validate --rrd wrote no recording" >&2; exit 1; }
# A(M)GPD validation of every T-LESS and YCB-V model (10^5 rotations, one shared descent graph;
# exit 1 on any incorrect minimum).
"$GPSYM" validate "$GPSYM_SHARED/data/tless/models" "$GPSYM_SHARED/data/ycbv/models"

# The Python package (scripts/test_python.sh: a venv, the wheel, pytest with numpy, Ray and torch;
# torch is PyPI's CUDA build, 5.6 GB installed, left out with GPSYM_TEST_TORCH=0: docs/build.md).
# Its wheel is built in the dev profile of the shared target dir (deps at opt-level 3, as the
# test build), still under clippy-driver: that lints the Python crate and the library without
# features. The README's `pip install ./python` builds the release wheel.
step "Python package: wheel, pytest (numpy, torch, Ray with 2 workers)"
# A hard limit on each part, so that a hung interpreter fails this step with its log instead of
# running into CI's limit of 90 min (the step takes 2-8 min; docs/build.md): at most 30 min, and
# never past 80 min since the start. The logs go to files, not through a pipe, which a leftover
# daemon holding it open would keep from ending.
python_limit_s() {
    local left_s=$(( 4800 - ($(date +%s) - T0) ))
    echo "${GPSYM_PYTHON_TIMEOUT_S:-$(( left_s < 1800 ? (left_s > 300 ? left_s : 300) : 1800 ))}"
}
# Fails the step with its log and why; $1 the exit status, $2 the limit it ran under, $3 what.
python_check() {
    case $1 in
        0) ;;
        124|137) echo "error: $3 ran past $2 s (GPSYM_PYTHON_TIMEOUT_S)" >&2; exit 1 ;;
        *) echo "error: $3 failed (exit $1)" >&2; exit 1 ;;
    esac
}
py_rc=0
wait "$py_deps_pid" || py_rc=$?
cat "$CI_DIR"/python-deps.log
python_check "$py_rc" "$py_deps_limit_s" "installing the Python tests' dependencies"
py_limit_s=$(python_limit_s)
MATURIN_PEP517_ARGS="--profile dev" GPSYM_BIN="$GPSYM" GPSYM_PYTHON_STEPS="wheel pytest" \
    timeout -k 30 "$py_limit_s" scripts/test_python.sh > "$CI_DIR"/python.log 2>&1 || py_rc=$?
cat "$CI_DIR"/python.log
python_check "$py_rc" "$py_limit_s" "the Python step"

# The default-feature binary (`cargo install --path .`: no rerun, no trainer) compiles its
# fallbacks, linted; its dependencies are those of the wheel's build plus clap and plotters.
# (Built beside pytest instead, it saved 4 s of 238: both are CPU-bound.)
step "the default-feature binary (clippy -D warnings)"
cargo build --bin gpsym

step "all passed"
# pytest -q ends with "N passed[, M skipped] in T s".
py_passed=$(awk '/ passed/ { for (i = 1; i < NF; i++) if ($(i + 1) ~ /^passed/) p = $i } END { print p + 0 }' "$CI_DIR"/python.log)
echo "tests: $((rust_passed + py_passed)) passed, $rust_failed failed (Rust $rust_passed, Python $py_passed)"
