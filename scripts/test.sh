#!/usr/bin/env bash
# The whole test suite on a fresh machine: installs Mesa's lavapipe (software Vulkan, for the
# wgpu backend's tests) when no Vulkan driver is present, then runs every test of every feature.
# The real-data tests read ../shared (or $GPSYM_SHARED) and fail loudly when it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
    command -v apt-get >/dev/null || { echo "error: no Vulkan driver, and no apt-get to install Mesa's lavapipe (mesa-vulkan-drivers)" >&2; exit 1; }
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq mesa-vulkan-drivers
fi
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
exec cargo test --all-features "$@"
