#!/usr/bin/env bash
# Installs the SDK from the build tree into a scratch prefix, builds client_sdk/examples against
# the installed package (find_package(PointCull)), and runs the example on a frame.
#   sdk_install_test.sh BUILD_DIR SOURCE_DIR FRAME.pcd
set -euo pipefail
build_dir=$1 source_dir=$2 frame=$3
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
cmake --install "$build_dir" --prefix "$scratch/prefix" >/dev/null
cmake -S "$source_dir/client_sdk/examples/robot_stream" -B "$scratch/build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$scratch/build" >/dev/null
# The example must not have picked up the build tree: it links the installed library.
libs=$(ldd "$scratch/build/robot_cull")  # not piped into grep -q: SIGPIPE would fail the pipeline
if [[ "$libs" != *"$scratch/prefix/lib/libpointcull_client_sdk"* ]]; then
  echo "robot_cull is not linked against the installed SDK:"; echo "$libs"; exit 1
fi
"$scratch/build/robot_cull" "$frame" "$frame"
