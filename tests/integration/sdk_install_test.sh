#!/usr/bin/env bash
# Installs the SDK from the build tree into a scratch prefix, builds client_sdk/examples against
# the installed package (find_package(PointCull)), runs the example on a frame offline, then
# streams the frame through the SDK session to an installed pointcull-server.
#   sdk_install_test.sh BUILD_DIR SOURCE_DIR FRAME.pcd [EXTRA_FLAGS]
# EXTRA_FLAGS: compile and link flags for the example (the sanitized build's SDK needs its runtime).
set -euo pipefail
build_dir=$1 source_dir=$2 frame=$3 extra_flags=${4:-}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
# What a robot installs (the sdk component) and, for the streaming half, the server beside it.
cmake --install "$build_dir" --prefix "$scratch/prefix" --component sdk >/dev/null
cmake --install "$build_dir" --prefix "$scratch/prefix" --component server >/dev/null
cmake -S "$source_dir/client_sdk/examples/robot_stream" -B "$scratch/build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$extra_flags" -DCMAKE_EXE_LINKER_FLAGS="$extra_flags" >/dev/null
cmake --build "$scratch/build" >/dev/null
# The example must not have picked up the build tree: it links the installed library.
libs=$(ldd "$scratch/build/robot_cull")  # not piped into grep -q: SIGPIPE would fail the pipeline
if [[ "$libs" != *"$scratch/prefix/lib/libpointcull_session"* || "$libs" != *"$scratch/prefix/lib/libpointcull_wire"* ]]; then
  echo "robot_cull is not linked against the installed SDK:"; echo "$libs"; exit 1
fi
"$scratch/build/robot_cull" "$frame" "$frame"

"$scratch/prefix/bin/pointcull-server" --listen=127.0.0.1:0 --metrics-listen= \
  --port-file="$scratch/port" >"$scratch/server.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null; rm -rf "$scratch"' EXIT
for _ in $(seq 1 200); do [[ -s "$scratch/port" ]] && break; sleep 0.05; done
"$scratch/build/robot_cull" --target "127.0.0.1:$(head -n1 "$scratch/port")" "$frame" "$frame" "$frame"
