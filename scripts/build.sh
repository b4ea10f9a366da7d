#!/usr/bin/env bash
# Configures and builds PointCull into build/ (Release, Ninja, ccache when present).
# Environment: POINTCULL_BUILD_DIR (default build), POINTCULL_WERROR=ON to fail on warnings,
# POINTCULL_JOBS (default: number of cores), extra CMake arguments as "$@".
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${POINTCULL_BUILD_DIR:-build}
jobs=${POINTCULL_JOBS:-$(nproc)}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DPOINTCULL_WERROR="${POINTCULL_WERROR:-OFF}" "$@" >/dev/null
cmake --build "$build_dir" -j "$jobs"
