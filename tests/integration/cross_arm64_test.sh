#!/usr/bin/env bash
# The robot SDK on 64-bit ARM: cross-built with Debian's crossbuild-essential-arm64 against Debian's
# arm64 gRPC, protobuf and Draco (installed beside this machine's through multiarch), its unit tests
# run under qemu-user-static, its session streaming to this machine's x86-64 pointcull-server on
# loopback (a robot talking to its cloud), and the payloads arm64 makes of one frame (raw, voxel,
# Draco, and the culler's filtered, voxelized, entropy-tested one) compared byte for byte with
# this machine's.
#   cross_arm64_test.sh BUILD_DIR SOURCE_DIR PARITY_PROGRAM SERVER_PROGRAM
set -euo pipefail
build_dir=$1 source_dir=$2 parity=$3 server=$4
arm="$build_dir/arm64-sdk"
scratch=$(mktemp -d)
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$scratch"
}
trap cleanup EXIT
for tool in aarch64-linux-gnu-g++ qemu-aarch64-static; do
  command -v "$tool" >/dev/null || { echo "FAIL: $tool missing (scripts/install-deps.sh installs it)"; exit 1; }
done
for f in /usr/lib/aarch64-linux-gnu/cmake/grpc/gRPCConfig.cmake /usr/lib/aarch64-linux-gnu/libprotobuf.so \
         /usr/lib/aarch64-linux-gnu/cmake/draco/draco-config.cmake /usr/lib/aarch64-linux-gnu/libgomp.so.1; do
  [[ -e "$f" ]] || { echo "FAIL: $f missing: Debian's arm64 packages are not installed beside this machine's (scripts/install-deps.sh installs them)"; exit 1; }
done
cmake -S "$source_dir" -B "$arm" -G Ninja --toolchain "$source_dir/cmake/aarch64-linux-gnu.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DPOINTCULL_BUILD_SERVER=OFF -DPOINTCULL_WITH_PCL=OFF \
  -DPOINTCULL_WITH_DRACO=ON -DPOINTCULL_WITH_SESSION=ON -DPOINTCULL_WERROR="${POINTCULL_WERROR:-OFF}" \
  >"$scratch/configure.log" 2>&1 || { cat "$scratch/configure.log"; exit 1; }
cmake --build "$arm" -j "${POINTCULL_JOBS:-$(nproc)}" >"$scratch/build.log" 2>&1 || { tail -30 "$scratch/build.log"; exit 1; }
file "$arm/tests/sdk/pointcull_sdk_unit_tests" | grep -q "ARM aarch64" || { echo "FAIL: not an arm64 build"; exit 1; }
if grep -rq "x86_64-linux-gnu" "$arm/build.ninja"; then
  echo "FAIL: the arm64 link lines name x86-64 libraries:"; grep -o "[^ ]*x86_64-linux-gnu[^ ]*" "$arm/build.ninja" | sort -u | head; exit 1
fi
(cd "$arm" && ctest --output-on-failure) || { echo "FAIL: the SDK's unit tests under qemu-aarch64"; exit 1; }
# The one arm64 C library the multiarch packages brought (see the toolchain file for why not -L).
qemu=(qemu-aarch64-static)

mkdir -p "$scratch/x86" "$scratch/arm64"
"$parity" "$scratch/x86" >/dev/null
"${qemu[@]}" "$arm/tests/sdk/pointcull_payload_parity" "$scratch/arm64" "$scratch/x86/frame.f32" >/dev/null
failures=0
for f in payload_raw.bin payload_voxel.bin payload_draco.bin culled.bin; do
  if [[ ! -s "$scratch/arm64/$f" ]]; then
    echo "FAIL: arm64 made no $f"; failures=$((failures + 1))
  elif cmp -s "$scratch/x86/$f" "$scratch/arm64/$f"; then
    echo "$f: $(stat -c %s "$scratch/x86/$f") bytes, identical on arm64 and x86-64"
  else
    echo "FAIL: $f differs between arm64 and x86-64"; failures=$((failures + 1))
  fi
done

port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$server" --listen "127.0.0.1:$port" >"$scratch/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 300); do
  if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then break; fi
  kill -0 "$server_pid" 2>/dev/null || { echo "FAIL: pointcull-server exited:"; cat "$scratch/server.log"; exit 1; }
  sleep 0.1
done
for codec in voxel draco; do
  if out=$(timeout 300 "${qemu[@]}" "$arm/tests/sdk/pointcull_session_probe" "127.0.0.1:$port" "$codec" \
             "$scratch/x86/frame.f32" 5 2>&1) && grep -q "session probe: clean" <<<"$out"; then
    grep "^codec" <<<"$out" | sed 's/^/arm64 session to the x86-64 server: /'
  else
    echo "FAIL: the arm64 session ($codec) against the x86-64 server:"; tail -8 <<<"$out"; failures=$((failures + 1))
  fi
done
if ((failures > 0)); then exit 1; fi
echo "arm64 sdk: clean"
