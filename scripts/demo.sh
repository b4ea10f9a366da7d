#!/usr/bin/env bash
# The demo session end to end: installs and builds, starts pointcull-server on loopback, and runs a
# simulated robot's lap around object set A through the SDK's culler; the frames it sends stream to
# the server, every result is printed, then the server stops.
# Extra arguments go to pointcull-stream (e.g. --set C, --codec draco, or --pcd FILE ...).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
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
port=$(cat "$work/port")
echo "demo: pointcull-server on 127.0.0.1:$port"
"$build_dir/tools/pointcull-stream" --target "127.0.0.1:$port" --set A "$@"
