#!/usr/bin/env bash
# Configure and build one preset (default: release) with all cores; everything, or only the
# targets named after the preset.
#   bash scripts/build.sh [preset] [target ...]     e.g. scripts/build.sh release aquaev
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
shift || true
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)" "${targets[@]}"
