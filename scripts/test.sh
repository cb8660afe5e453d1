#!/usr/bin/env bash
# Command 2 of the README: install dependencies, build (release preset) and run the whole test suite.
#   bash scripts/test.sh             all tests (heavy ones included)
#   AQUAEV_TEST_LABEL=unit bash scripts/test.sh   only tests with that ctest label
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh release
args=(--preset release)
[ -n "${AQUAEV_TEST_LABEL:-}" ] && args+=(-L "${AQUAEV_TEST_LABEL}")
ctest "${args[@]}"
