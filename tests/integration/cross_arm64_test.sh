#!/usr/bin/env bash
# The robot SDK on 64-bit ARM: cross-built with Debian's crossbuild-essential-arm64 (wire + cull;
# the session not yet: it needs Debian's arm64 gRPC and protobuf installed beside the build
# machine's through multiarch, which apt allows, but this test does not do yet), its
# unit tests run under qemu-user-static, and the payloads arm64 makes of one frame (raw, voxel,
# and the culler's filtered, voxelized, entropy-tested one) compared byte for byte with this
# machine's.
#   cross_arm64_test.sh BUILD_DIR SOURCE_DIR PARITY_PROGRAM
set -euo pipefail
build_dir=$1 source_dir=$2 parity=$3
arm="$build_dir/arm64-sdk"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
for tool in aarch64-linux-gnu-g++ qemu-aarch64-static; do
  command -v "$tool" >/dev/null || { echo "FAIL: $tool missing (scripts/install-deps.sh installs it)"; exit 1; }
done
cmake -S "$source_dir" -B "$arm" -G Ninja --toolchain "$source_dir/cmake/aarch64-linux-gnu.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DPOINTCULL_BUILD_SERVER=OFF -DPOINTCULL_WITH_PCL=OFF \
  -DPOINTCULL_WITH_DRACO=OFF -DPOINTCULL_WITH_SESSION=OFF -DPOINTCULL_WERROR="${POINTCULL_WERROR:-OFF}" \
  >"$scratch/configure.log" 2>&1 || { cat "$scratch/configure.log"; exit 1; }
cmake --build "$arm" -j "${POINTCULL_JOBS:-$(nproc)}" >"$scratch/build.log" 2>&1 || { tail -30 "$scratch/build.log"; exit 1; }
file "$arm/tests/sdk/pointcull_sdk_unit_tests" | grep -q "ARM aarch64" || { echo "FAIL: not an arm64 build"; exit 1; }
(cd "$arm" && ctest --output-on-failure) || { echo "FAIL: the SDK's unit tests under qemu-aarch64"; exit 1; }

mkdir -p "$scratch/x86" "$scratch/arm64"
"$parity" "$scratch/x86" >/dev/null
qemu-aarch64-static -L /usr/aarch64-linux-gnu "$arm/tests/sdk/pointcull_payload_parity" "$scratch/arm64" \
  "$scratch/x86/frame.f32" >/dev/null
failures=0
for f in payload_raw.bin payload_voxel.bin culled.bin; do
  if cmp -s "$scratch/x86/$f" "$scratch/arm64/$f"; then
    echo "$f: $(stat -c %s "$scratch/x86/$f") bytes, identical on arm64 and x86-64"
  else
    echo "FAIL: $f differs between arm64 and x86-64"; failures=$((failures + 1))
  fi
done
if ((failures > 0)); then exit 1; fi
echo "arm64 sdk: clean"
