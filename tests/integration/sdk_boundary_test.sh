#!/usr/bin/env bash
# The boundary between the robot's SDK and the server, checked on what is built and installed:
#   - `cmake --install --component sdk` installs the SDK's libraries and public headers only: no
#     program, no internal header (no detail/), nothing of the decode sandbox;
#   - the installed SDK libraries (wire, cull, session) need no VTK, and export only public API:
#     no pointcull::detail symbol, nothing of the decoder launcher or its helpers;
#   - `--component server` installs the server's programs and no header;
#   - nothing under service/ includes a header of tools/, and the project root is no include path.
#   sdk_boundary_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build_dir=$1 source_dir=$2
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

cmake --install "$build_dir" --prefix "$scratch/sdk" --component sdk >/dev/null
if [[ -d "$scratch/sdk/bin" ]]; then fail "the sdk component installs programs: $(ls "$scratch/sdk/bin")"; fi
if find "$scratch/sdk/include" -path '*detail*' | grep -q .; then fail "detail/ headers installed"; fi
for lib in wire cull session; do
  so="$scratch/sdk/lib/libpointcull_$lib.so"
  [[ -e "$so" ]] || { fail "$so not installed"; continue; }
  deps=$(ldd "$so")
  if [[ "$deps" == *vtk* ]]; then fail "libpointcull_$lib links VTK: $(grep -o 'libvtk[^ ]*' <<<"$deps" | head -3 | tr '\n' ' ')"; fi
  symbols=$(nm -DC --defined-only "$so")
  internal=$(grep -E 'pointcull::(detail|sandbox)::|::Impl::|Launcher|DecoderHelper|DecodeContained|\.resolver' <<<"$symbols" || true)
  if [[ -n "$internal" ]]; then fail "libpointcull_$lib exports internal symbols:"; echo "$internal" | head -5; fi
  echo "libpointcull_$lib: $(wc -l <<<"$deps") shared libraries, $(grep -c ' T ' <<<"$symbols") exported functions"
done
for header in "$scratch"/sdk/include/pointcull/*.h; do
  if grep -qE '#include [<"](grpc|absl|draco|decode/|core/)' "$header"; then
    fail "public header $(basename "$header") includes a server or third-party header"
  fi
done

cmake --install "$build_dir" --prefix "$scratch/server" --component server >/dev/null
[[ -x "$scratch/server/bin/pointcull-server" ]] || fail "the server component has no pointcull-server"
if [[ -d "$scratch/server/include" ]]; then fail "the server component installs headers"; fi

# Arrows: service/ never includes tools/ (by either path form), the project root is no include path.
tool_dirs=$(cd "$source_dir/tools" && find . -mindepth 1 -maxdepth 1 -type d -printf '%f|' | sed 's/|$//')
wrong=$(grep -rnE "#include \"(tools/|($tool_dirs)/)" "$source_dir/service" || true)
if [[ -n "$wrong" ]]; then fail "service/ includes tools/:"; echo "$wrong"; fi
root=$(cd "$source_dir" && pwd)
if grep -qE -- "-(I|isystem ?)$root( |\")" "$build_dir/compile_commands.json"; then
  fail "the project root is an include path:"; grep -oE -- "-(I|isystem ?)$root( |\")" "$build_dir/compile_commands.json" | sort -u
fi

if ((failures > 0)); then echo "sdk boundary: $failures failure(s)"; exit 1; fi
echo "sdk boundary: clean"
