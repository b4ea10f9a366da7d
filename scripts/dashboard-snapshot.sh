#!/usr/bin/env bash
# Renders the Grafana dashboard's key panels to docs/images/dashboard_panels.png without Grafana:
# the Prometheus integration test streams a robot's frames for SECONDS (default 60) to a real
# pointcull-server scraped by a real Prometheus, then plots the dashboard's queries with gnuplot.
#   scripts/dashboard-snapshot.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --build >/dev/null
scripts/build.sh >/dev/null
build_dir=${POINTCULL_BUILD_DIR:-build}
POINTCULL_DASHBOARD_SECONDS=${1:-60} POINTCULL_DASHBOARD_PNG="$PWD/docs/images/dashboard_panels.png" \
  "$build_dir/tests/pointcull_integration_tests" --gtest_filter='PrometheusTest.*'
echo "dashboard-snapshot: docs/images/dashboard_panels.png"
