#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs the packages, builds, runs ctest.
# Real-data tests use ../shared/data or $POINTCULL_DATA_DIR; without the data they are skipped and
# listed at the end. POINTCULL_REQUIRE_DATA=1 (CI) makes missing data a failure. Then every fuzz
# target runs for POINTCULL_FUZZ_SECONDS (default 15).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
build_dir=${POINTCULL_BUILD_DIR:-build}

data_dir=${POINTCULL_DATA_DIR:-$(pwd)/../shared/data}
if [[ ! -d "$data_dir/real" ]]; then
  if [[ "${POINTCULL_REQUIRE_DATA:-0}" == "1" ]]; then
    echo "test.sh: real test data not found at $data_dir and POINTCULL_REQUIRE_DATA=1" >&2
    exit 1
  fi
  echo "################################################################################"
  echo "# test.sh: real test data NOT FOUND at $data_dir"
  echo "# Tests that need it will be SKIPPED (listed at the end). Set POINTCULL_DATA_DIR."
  echo "################################################################################"
fi
export POINTCULL_DATA_DIR="$data_dir"

# The servers tests start keep every frame however long two busy cores (or a sanitizer) take: the
# production queue budget (40 ms) and waiting bound are for replicas loaded by their robots, and
# the overload tests set their own (tests/support/test_deadlines.h says the same for test binaries).
export POINTCULL_QUEUE_BUDGET_MS="${POINTCULL_QUEUE_BUDGET_MS:-600000}"
export POINTCULL_MAX_WAITING_FRAMES="${POINTCULL_MAX_WAITING_FRAMES:-1000000}"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
status=0
(cd "$build_dir" && ctest --output-on-failure -j "${POINTCULL_JOBS:-$(nproc)}" --timeout 600) \
  | tee "$log" || status=$?
# The decoders that face the network, fuzzed for a bounded time (libFuzzer + ASan + UBSan;
# POINTCULL_FUZZ_SECONDS per target, 0 skips; long runs: scripts/fuzz.sh 3600).
fuzz_seconds=${POINTCULL_FUZZ_SECONDS:-15}
if [[ "$fuzz_seconds" != "0" ]]; then
  scripts/fuzz.sh "$fuzz_seconds" || status=1
fi
if grep -q "Skipped" "$log"; then
  echo "################################################################################"
  echo "# test.sh: SKIPPED tests (missing real data or prerequisites):"
  grep "Skipped" "$log" | sed 's/^/#   /'
  echo "################################################################################"
fi
exit $status
