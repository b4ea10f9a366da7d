#!/usr/bin/env bash
# Builds the SDK's decoders with clang, libFuzzer, AddressSanitizer and UBSan into build-fuzz/ and
# runs every fuzz target for SECONDS (default 20) from the committed seed corpus
# (tests/fuzz/corpus/<target>). A crash, a hang (> 10 s an input) or one allocation over 2 GB
# fails (the process may grow to 4 GB: ASan keeps freed memory in quarantine over long runs).
#   scripts/fuzz.sh [SECONDS] [TARGET ...]
# Long runs: scripts/fuzz.sh 3600 voxel   (findings land in build-fuzz/findings/)
# A run of N executions instead of a time: POINTCULL_FUZZ_RUNS=10000000 scripts/fuzz.sh 0 draco
# More libFuzzer flags: POINTCULL_FUZZ_FLAGS="-entropic=0" (stream's long runs: its entropic
# bookkeeping was a quarter of the time).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-20}
shift || true
targets=("$@")
if ((${#targets[@]} == 0)); then targets=(payload_header voxel raw draco pcl_octree stream); fi
# POINTCULL_FUZZ_SANITIZERS=undefined builds without ASan (into build-fuzz-undefined/), for long runs
# of the Draco and PCL octree targets: their decoders run in helper processes (service/decode/contained_decode.h)
# whose death is the contained outcome, and under ASan every attacker-sized allocation in PCL
# (production: std::bad_alloc, answered inside the helper) kills the helper, and ASan's decodes run
# into their deadlines far more often (CI's 15-s PCL run: ~100 executions a second), so 10 M
# executions would take more than a day. The parent's side of those targets runs under ASan in
# CI's bounded runs.
sanitizers=${POINTCULL_FUZZ_SANITIZERS:-address,undefined}
default_dir=build-fuzz
[[ "$sanitizers" != "address,undefined" ]] && default_dir=build-fuzz-${sanitizers//,/-}
build_dir=${POINTCULL_FUZZ_BUILD_DIR:-$default_dir}
CC=clang CXX=clang++ cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPOINTCULL_FUZZ=ON -DPOINTCULL_FUZZ_SANITIZERS="$sanitizers" >/dev/null
cmake --build "$build_dir" -j "${POINTCULL_JOBS:-$(nproc)}" >/dev/null
mkdir -p "$build_dir/findings"
status=0
for t in "${targets[@]}"; do
  seeds=tests/fuzz/corpus/$t
  work=$(mktemp -d)
  # libFuzzer writes new inputs into the first corpus directory: a scratch copy, not the repository.
  cp -r "$seeds"/. "$work"/ 2>/dev/null || true
  log="$build_dir/findings/$t.log"
  started=$SECONDS
  budget=(-max_total_time="$seconds")
  # Draco and PCL spend seconds on some crafted streams until the helper's deadline cuts them: an
  # expected, contained outcome, but mutating those inputs again and again would make them most of
  # the run. Units are weighted by their speed instead.
  case $t in draco | pcl_octree) budget+=(-entropic_scale_per_exec_time=1) ;; esac
  if [[ -n "${POINTCULL_FUZZ_RUNS:-}" ]]; then budget=(-runs="$POINTCULL_FUZZ_RUNS"); fi
  read -r -a extra <<<"${POINTCULL_FUZZ_FLAGS:-}"
  budget+=("${extra[@]}")
  if "$build_dir/tests/fuzz/fuzz_$t" "$work" "${budget[@]}" -timeout=10 -rss_limit_mb=4096 -malloc_limit_mb=2048 \
      -max_len=65536 -print_final_stats=1 -artifact_prefix="$build_dir/findings/$t-" >"$log" 2>&1; then
    # The parent's final stats come last (PCL's decoder runs in forked children, which print theirs).
    runs=$(grep -o "stat::number_of_executed_units: *[0-9]*" "$log" | tail -1 | grep -o "[0-9]*$" || echo "?")
    contained=$(find "$build_dir/findings" -name "$t-crash-*" -newer "$work" 2>/dev/null | wc -l)
    note=""
    if ((contained > 0)); then
      note=" ($contained inputs made the decoder report inside its helper process: answered as corrupt)"
      find "$build_dir/findings" -name "$t-crash-*" -newer "$work" -delete
    fi
    helpers=$(grep -o "helper outcomes:.*" "$log" | tail -1 || true)
    [[ -n "$helpers" ]] && note="$note; $helpers"
    echo "fuzz: $t clean, $runs executions in $((SECONDS - started)) s$note"
  else
    echo "fuzz: $t FAILED (see $log):"
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5
    status=1
  fi
  rm -rf "$work"
done
exit $status
