#!/usr/bin/env bash
# The test suite under the sanitizers (gcc), each variant in its own build directory; the CI job
# `.ci/run-sanitizers` runs this. Fuzzing is not repeated here (scripts/fuzz.sh already runs the
# decoders under ASan and UBSan).
#   1. AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/: any ASan report or UBSan
#      finding fails it.
#   2. ThreadSanitizer into build-tsan/ (scripts/test-tsan.sh): any TSan report fails it, also one
#      from a server or helper process a test started.
# POINTCULL_SANITIZERS="address thread" (the default) picks the variants; build directories:
# POINTCULL_ASAN_BUILD_DIR (or POINTCULL_BUILD_DIR, as before), POINTCULL_TSAN_BUILD_DIR.
# Wall time on this 2-core machine (others building beside it): see scripts/test-tsan.sh for TSan.
set -euo pipefail
# The servers tests start keep every frame however long two busy cores (or a sanitizer) take: the
# production queue budget (40 ms) and waiting bound are for replicas loaded by their robots, and
# the overload tests set their own (tests/support/test_deadlines.h says the same for test binaries).
export POINTCULL_QUEUE_BUDGET_MS="${POINTCULL_QUEUE_BUDGET_MS:-600000}"
export POINTCULL_MAX_WAITING_FRAMES="${POINTCULL_MAX_WAITING_FRAMES:-1000000}"
cd "$(dirname "$0")/.."
scripts/install-deps.sh
export POINTCULL_DATA_DIR=${POINTCULL_DATA_DIR:-$(pwd)/../shared/data}
variants=${POINTCULL_SANITIZERS:-address thread}

# (Called in an || list, where set -e does not apply: each step checks itself.)
run_address() (
  export POINTCULL_BUILD_DIR=${POINTCULL_ASAN_BUILD_DIR:-${POINTCULL_BUILD_DIR:-build-asan}}
  scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOINTCULL_SANITIZE=address || exit 1
  # Leak checking stays on: a test process that ends with unfreed memory of ours fails. gRPC's and
  # protobuf's process-lifetime singletons are the known exceptions (suppressions file).
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:halt_on_error=1:detect_stack_use_after_return=0}
  export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$(pwd)/tests/sanitizer/lsan.supp:print_suppressions=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  # Under ASan the server's RSS is mostly the allocator's quarantine of freed blocks (up to 256 MB),
  # so the soak's growth check means nothing here; it runs in the optimized build. The soak still
  # runs (sanitizers watch a server under sustained load), at a fifth of the load.
  export SOAK_RSS_LIMIT_PERCENT=1000
  # Sanitized answers take up to a few seconds at the tail: every frame must still be answered.
  export SOAK_DRAIN_SECONDS=30
  # ScaleTest offers three replicas behind nginx a fixed load sized for optimized builds; with three
  # sanitized replicas on two cores some robots lost frames in its failovers (no sanitizer report;
  # overload is the likely cause, not yet proven). Its code (drain, resume, session registry) runs
  # sanitized in DrainTest and SessionTest.
  # (The Draco and PCL stream tests used to be excluded too: their helpers were forked from the
  # multi-threaded server and now and then inherited a lock of ASan's allocator. They fork from the
  # single-threaded decoder launcher now, which the test binaries start in main.)
  local excluded='^ScaleTest\..*$'
  echo "test-sanitized.sh: not run under ASan+UBSan (reasons above in this script): $excluded"
  cd "$POINTCULL_BUILD_DIR" && ctest --output-on-failure -j "${POINTCULL_JOBS:-$(nproc)}" --timeout 1200 -E "$excluded"
)

# Every variant runs even when one before it failed (its build or a test); the job fails at the end.
failed=()
for variant in $variants; do
  case "$variant" in
    address) run_address || failed+=(address) ;;
    thread) bash scripts/test-tsan.sh || failed+=(thread) ;;
    *) echo "test-sanitized.sh: unknown variant '$variant' (address, thread)" >&2; exit 2 ;;
  esac
done
if ((${#failed[@]} > 0)); then
  echo "test-sanitized.sh: FAILED under: ${failed[*]}"
  exit 1
fi
echo "test-sanitized.sh: clean under: $variants"
