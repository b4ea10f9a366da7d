#!/usr/bin/env bash
# The test suite built with ThreadSanitizer (gcc, RelWithDebInfo) into build-tsan/: every test,
# and any TSan report fails the run, also one written by a process a test started and never
# checks (a server replica, a decoder helper, a tool).
# scripts/test-sanitized.sh runs this after the ASan+UBSan suite; `.ci/run-sanitizers` runs both.
#
# Our code is instrumented; Debian's gRPC, absl, protobuf, PCL, Draco and libgomp are not, so TSan
# sees neither their accesses nor their synchronisation. tests/sanitizer/tsan.supp lists the
# reports that lie inside them (each entry with its reason); where our code needs an order that
# gRPC keeps inside its library, the code states it (client_sdk/internal/pointcull_internal/
# tsan_handoff.h) or takes our own lock, and the generated message code is built uninstrumented
# (protos/CMakeLists.txt).
#
# Wall time on this 2-core machine, other engineers building beside it (load 2-4): the ctest run
# of all 218 tests (-j2) 512 s and 549 s; of all 242 on 0418363, 661 s (with builds beside it);
# the whole script with an incremental build 8.6-9.2 min;
# a TSan build from scratch ~12 min at -j2. The longest tests: FilterQualityTest 50 s,
# StreamServiceTest.RealFrames... 41 s, ScaleTest 18 s, DrainTest.RobotsConnecting... 15 s.
# No test is excluded: ScaleTest (excluded under ASan, where three sanitized replicas overloaded
# the two cores) passed under TSan, alone (18.5 s, 19.5 s) and in the parallel run (17.7 s).
# No test needed a longer timeout either: the ones that once needed it (DrainTest's 120 s
# watchdog) were slow only while TSan was printing thousands of reports.
set -euo pipefail
# The servers tests start keep every frame however long two busy cores (or a sanitizer) take: the
# production queue budget (40 ms) and waiting bound are for replicas loaded by their robots, and
# the overload tests set their own (tests/support/test_deadlines.h says the same for test binaries).
export POINTCULL_QUEUE_BUDGET_MS="${POINTCULL_QUEUE_BUDGET_MS:-600000}"
export POINTCULL_MAX_WAITING_FRAMES="${POINTCULL_MAX_WAITING_FRAMES:-1000000}"
cd "$(dirname "$0")/.."
build_dir=${POINTCULL_TSAN_BUILD_DIR:-build-tsan}
export POINTCULL_BUILD_DIR=$build_dir
export POINTCULL_DATA_DIR=${POINTCULL_DATA_DIR:-$(pwd)/../shared/data}
scripts/build.sh -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPOINTCULL_SANITIZE=thread

# Every process writes its reports to $reports/tsan.PID (log_path) instead of stderr: a server that
# a test ends with SIGKILL or a helper killed at its deadline would otherwise take its report with
# it unread. The files are checked after the run. halt_on_error: the first report ends the process
# (exit code 66), so the test that caused it fails too.
reports=$(pwd)/$build_dir/tsan-reports
rm -rf "$reports" && mkdir -p "$reports"
# history_size=7 (the most: 4M remembered accesses per thread, ~32 MB a thread; default 2): a report whose
# earlier access was made by gRPC's code is matched by that access's frames (tsan.supp), which
# TSan must still have; with the default it had lost them once in three runs (a server call's
# memory recycled by libgrpc++ after a DrainTest round: "failed to restore the stack").
# At 4 it lost one once more on 2026-12-17 (DrainTest: gRPC's CallOnDone freeing what a server
# thread wrote, the earlier stack not restored, so no entry could match it).
# No die_after_fork=0: decoder helpers fork from the single-threaded launcher (or, with the
# launcher gone, from the server) and never start a thread, so TSan has no fork to refuse.
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:history_size=7:suppressions=$(pwd)/tests/sanitizer/tsan.supp:log_path=$reports/tsan}
# libgomp is not instrumented and hands work to its pool threads through futexes TSan cannot see,
# so our one OpenMP region (SceneEntropy's reduction, client_sdk/cull/scene_entropy.cc) was
# reported as races on its own shared variables (SceneEntropyTest, EntropyParityTest). One OpenMP
# thread: the same code, run by the team's only member (libsvm's and PCL's loops likewise).
export OMP_NUM_THREADS=1
# The soak at a fifth of the load (tests/CMakeLists.txt) and with the ASan variant's time for the
# last answers. Its RSS check is off here, as under ASan: with history_size=7 the server's resident
# memory is mostly TSan's per-thread history, which fills as the threads run (195 -> 212 MB from 12
# to 97 s, and on; +8.6-11.4 % in 30-60 s runs, against +2.8 % with history_size=2 and +1.1 %
# for the optimized server over 90 s at five times the load). The optimized soak (the README's test
# command) keeps the check, at 5 %; this one still wants every frame answered, no report and flat
# descriptors.
export SOAK_RSS_LIMIT_PERCENT=1000
export SOAK_DRAIN_SECONDS=30
status=0
(cd "$build_dir" && ctest --output-on-failure -j "${POINTCULL_JOBS:-$(nproc)}" --timeout 1200) || status=$?

# The decoder tests' unbounded allocation hits its helper's address-space limit on purpose, and
# TSan's allocator ends that helper with an out-of-memory report (the test checks its exit code):
# that report is expected; any other is a failure.
expected=0 unexpected=()
for f in "$reports"/tsan.*; do
  [[ -e "$f" ]] || continue
  if grep -q "ERROR: ThreadSanitizer: allocator is out of memory" "$f" && ! grep -q "WARNING: ThreadSanitizer" "$f"; then
    expected=$((expected + 1))
  else
    unexpected+=("$f")
  fi
done
echo "test-tsan.sh: $expected expected out-of-memory report(s) of decoder helpers at their limit"
if ((${#unexpected[@]} > 0)); then
  echo "test-tsan.sh: FAILED: ThreadSanitizer reports in ${#unexpected[@]} process(es):"
  for f in "${unexpected[@]}"; do echo "=== $f"; cat "$f"; done
  status=1
fi
exit $status
