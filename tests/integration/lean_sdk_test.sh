#!/usr/bin/env bash
# The lean robot SDK (-DPOINTCULL_BUILD_SERVER=OFF -DPOINTCULL_WITH_PCL=OFF): configures and builds
# it beside the main build, installs the sdk component, and checks that no installed library needs
# PCL or VTK (ldd), that the PCL-only parts are absent, and that a robot program built against the
# installed package (tests/lean) culls, encodes and decodes, and hears codec_mismatch for PCL's
# octree codec. Prints the libraries' sizes and dependency counts.
#   lean_sdk_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$1 source_dir=$2
lean="$build_dir/lean-sdk"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

configure_log=$(cmake -S "$source_dir" -B "$lean" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DPOINTCULL_BUILD_SERVER=OFF -DPOINTCULL_WITH_PCL=OFF -DPOINTCULL_WERROR="${POINTCULL_WERROR:-OFF}" 2>&1) ||
  { echo "$configure_log"; exit 1; }
grep -q "without PCL" <<<"$configure_log" || fail "configure does not say the build has no PCL"
cmake --build "$lean" -j "${POINTCULL_JOBS:-$(nproc)}" >"$scratch/build.log" 2>&1 || { tail -30 "$scratch/build.log"; exit 1; }
cmake --install "$lean" --prefix "$scratch/prefix" --component sdk >/dev/null

for lib in wire cull session proto; do
  so="$scratch/prefix/lib/libpointcull_$lib.so"
  [[ -e "$so" ]] || { fail "$so not installed"; continue; }
  deps=$(ldd "$so")
  if grep -qE 'libpcl|libvtk' <<<"$deps"; then
    fail "libpointcull_$lib needs PCL or VTK: $(grep -oE 'lib(pcl|vtk)[^ ]*' <<<"$deps" | head -3 | tr '\n' ' ')"
  fi
  echo "libpointcull_$lib: $(stat -L -c %s "$so") bytes, $(wc -l <<<"$deps") shared libraries"
done
if [[ -e "$scratch/prefix/lib/libpointcull_pcd.so" ]]; then fail "libpointcull_pcd installed without PCL"; fi
if [[ -e "$scratch/prefix/include/pointcull/pcl_adapter.h" ]]; then fail "pcl_adapter.h installed without PCL"; fi
if [[ ! -e "$scratch/prefix/include/pointcull/pointcloud2_adapter.h" ]]; then fail "pointcloud2_adapter.h not installed"; fi

cmake -S "$source_dir/tests/lean" -B "$scratch/smoke" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" >/dev/null
cmake --build "$scratch/smoke" >"$scratch/smoke.log" 2>&1 || { tail -20 "$scratch/smoke.log"; exit 1; }
if grep -qE 'libpcl|libvtk' <<<"$(ldd "$scratch/smoke/lean_smoke")"; then fail "the robot program needs PCL or VTK"; fi
"$scratch/smoke/lean_smoke" || fail "the robot program on the lean SDK"

if ((failures > 0)); then echo "lean sdk: $failures failure(s)"; exit 1; fi
echo "lean sdk: clean"
