#!/usr/bin/env bash
# The whole test suite on a fresh machine, every feature: what `.ci/run` runs and the README's
# test command.
#   1. `cargo fmt --check`;
#   2. every unit, integration and doc test of every feature (rerun, train, wgpu; Mesa's lavapipe,
#      a software Vulkan driver, is installed when no Vulkan driver is present);
#   3. the CLI checks on the real data, with the test build's binary;
#   4. `cargo clippy --all-targets -- -D warnings` on the core (enforced), then with every feature
#      (reported; enforced once the feature-gated code is clean).
# The real-data tests read ../shared (or $GPSYM_SHARED) and fail loudly when it is missing.
# Extra arguments go to `cargo test` (e.g. a test-name filter).
set -euo pipefail
cd "$(dirname "$0")/.."
export GPSYM_SHARED="${GPSYM_SHARED:-../shared}"
test -d "$GPSYM_SHARED/data" || { echo "error: shared data not found at $GPSYM_SHARED (set GPSYM_SHARED; see README, 'The real data')" >&2; exit 1; }
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
step() { printf '\n== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }

if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    step "installing Mesa's lavapipe (software Vulkan) for the wgpu test"
    command -v apt-get >/dev/null || { echo "error: no Vulkan driver, and no apt-get to install Mesa's lavapipe (mesa-vulkan-drivers)" >&2; exit 1; }
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers
fi

step "cargo fmt --check"
cargo fmt --all --check

step "cargo test --all-features"
mkdir -p target/ci
cargo test --all-features "$@" 2>&1 | tee target/ci/test.log

# One closing line for the whole run: the sum over every test binary and the doctests.
summary=$(awk '/^test result:/ { p += $4; f += $6 } END { printf "tests: %d passed, %d failed", p, f }' target/ci/test.log)

# The test build's binary (same features and profile: `cargo run` would rebuild the dependency
# graph without the dev-dependencies' feature unification).
GPSYM=target/debug/gpsym
step "CLI checks on the real data"
# T-LESS against BOP's annotations (exit 1 on any disagreement).
"$GPSYM" analyze "$GPSYM_SHARED/data/tless/models" --compare "$GPSYM_SHARED/data/tless/models/models_info.json"
# The loss validation on the bundled toy objects of every category, with a rerun recording.
"$GPSYM" validate assets --rrd target/ci/assets.rrd
test -s target/ci/assets.rrd || { echo "error: validate --rrd wrote no recording" >&2; exit 1; }
# A(M)GPD validation of every T-LESS and YCB-V model (10^5 rotations, one shared descent graph;
# exit 1 on any incorrect minimum).
"$GPSYM" validate "$GPSYM_SHARED/data/tless/models" "$GPSYM_SHARED/data/ycbv/models"

step "cargo clippy --all-targets -- -D warnings (core)"
cargo clippy --all-targets -- -D warnings
# The feature-gated code (rerun, train, wgpu) has never been linted clean: reported here, enforced
# once it is (docs/build.md).
step "cargo clippy --all-features --all-targets -- -D warnings (reported, not yet enforced)"
if ! cargo clippy --all-features --all-targets -- -D warnings; then
    echo "warning: clippy reports issues in the feature-gated code (not yet enforced; docs/build.md)" >&2
fi
step "all passed"
echo "$summary"
