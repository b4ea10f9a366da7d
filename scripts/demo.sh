#!/usr/bin/env bash
# The main job end to end: installs and builds, starts pointcull-server (built-in model) on
# loopback, and streams a simulated robot's lap around object set A through the SDK under five
# frame-selection policies (pointcull-bench): prints the paper's Table I rows, writes CSV and a plot
# to build/demo/, then stops the server.
# Extra arguments go to pointcull-bench (e.g. --sets A,B,C --seeds 3, or --replay DIR).
# `scripts/demo.sh --stream` instead prints every frame's result of one session (pointcull-stream).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --build
scripts/build.sh
build_dir=${POINTCULL_BUILD_DIR:-build}

work=$(mktemp -d)
server_pid=""
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    wait "$server_pid" || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT

"$build_dir/service/pointcull-server" --listen=127.0.0.1:0 --metrics-listen= \
  --port-file="$work/port" >"$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 1 200); do [[ -s "$work/port" ]] && break; sleep 0.05; done
if [[ ! -s "$work/port" ]]; then
  echo "demo: the server did not start:" >&2
  cat "$work/server.log" >&2
  exit 1
fi
port=$(head -n1 "$work/port")
echo "demo: pointcull-server on 127.0.0.1:$port"
if [[ "${1:-}" == "--stream" ]]; then
  shift
  "$build_dir/tools/pointcull-stream" --target "127.0.0.1:$port" --set A "$@"
else
  "$build_dir/tools/pointcull-bench" --target "127.0.0.1:$port" --sets A --seeds 1 \
    --out "$build_dir/demo" --no-progress "$@"
fi
