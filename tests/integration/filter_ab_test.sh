#!/usr/bin/env bash
# pointcull-filter-ab, the call-by-call A/B of two filter builds, on this build against a copy of
# itself: the two copies load apart (two files mapped), run every real frame and give identical
# outputs; one library reached through two paths, and a directory without the library, are refused
# with exit status 1 and a message saying why.
#   filter_ab_test.sh TOOL LIBRARY_DIR CONFIGURED_DATA_DIR
set -euo pipefail
tool=$1 library_dir=$2
data=${POINTCULL_DATA_DIR:-$3}
if [[ ! -d "$data/real" ]]; then
  if [[ "${POINTCULL_REQUIRE_DATA:-0}" == 1 ]]; then
    echo "FAIL: no real data at $data and POINTCULL_REQUIRE_DATA=1"
    exit 1
  fi
  echo "SKIPPED: no real data at $data (set POINTCULL_DATA_DIR)"  # ctest's SKIP_REGULAR_EXPRESSION
  exit 0
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
library=$(readlink -f "$library_dir/libpointcull_cull.so")
mkdir "$scratch/copy" "$scratch/empty"
cp "$library" "$scratch/copy/libpointcull_cull.so"
ln -s "$library" "$scratch/libpointcull_cull.so"  # the same file by another path
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

out=$("$tool" --baseline "$library_dir" --candidate "$scratch/copy" --data "$data" --reps 10) || fail "exit status $? on two copies of one build"
echo "$out"
[[ $(grep -c '\.pcd .* yes$' <<<"$out") == 3 ]] || fail "not three frames with identical outputs"
mapped() { readlink -f "$(sed -n "s/^$1: *//p" <<<"$out")"; }
[[ $(mapped baseline) == "$library" ]] || fail "the baseline was mapped from $(mapped baseline), not $library"
[[ $(mapped candidate) == "$scratch/copy/libpointcull_cull.so" ]] || fail "the candidate was mapped from $(mapped candidate), not its copy"

refused() {  # refused WHAT EXPECTED_MESSAGE ARGS...
  local what=$1 expected=$2 message status
  shift 2
  set +e
  message=$("$tool" "$@" --data "$data" --reps 10 2>&1)
  status=$?
  set -e
  [[ $status == 1 ]] || fail "$what: exit status $status, not 1"
  [[ "$message" == *"$expected"* ]] || fail "$what: no message '$expected' in: $message"
}
refused "a directory without the library" "cannot load $scratch/empty/libpointcull_cull.so" \
  --baseline "$library_dir" --candidate "$scratch/empty"
refused "one file by two paths" "are one library file" --baseline "$library_dir" --candidate "$scratch"

if ((failures)); then exit 1; fi
echo "filter ab: clean"
