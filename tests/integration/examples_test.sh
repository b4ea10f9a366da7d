#!/usr/bin/env bash
# The integrator examples (examples/) against a real pointcull-server: starts the server on a free
# loopback port, generates the Python stubs from protos/ into a scratch directory (Debian's protoc
# and grpc_python_plugin, the same protoc 3.21 the C++ build uses; python3-grpc-tools bundles an old
# protoc 3.5.1 and needs python3-pkg-resources it does not depend on) and runs
# examples/python/stream_client.py (RAW frames + Draco frames from Debian's draco_encoder), then
# runs `npm ci` for examples/node in a scratch copy and runs examples/node/stream_client.js (RAW +
# draco3d frames). Each client exits 0 only when every frame was answered without a FrameError
# and the stream ended OK. Prints "examples: clean" when both passed.
#   examples_test.sh SERVER_BINARY SOURCE_DIR [CACHE_DIR]
# CACHE_DIR (optional, e.g. under the build tree) keeps npm's download cache between runs; the
# source tree is never written to. Needs the npm registry (nothing else from the internet).
# Environment: POINTCULL_EXAMPLES_PYTHON (default /usr/bin/python3, the one Debian's python3-*
# packages install into), NODE / NPM (default node / npm on PATH).
set -euo pipefail
if (($# < 2)); then
  echo "usage: examples_test.sh SERVER_BINARY SOURCE_DIR [CACHE_DIR]" >&2
  exit 2
fi
server_bin=$1 source_dir=$2 cache_dir=${3:-}

fail() { echo "examples: FAIL: $*"; exit 1; }

# --- tools, each named with the Debian 12 package that provides it -------------------------------
[[ -x "$server_bin" ]] || fail "server binary '$server_bin' is not an executable"
[[ -f "$source_dir/protos/pointcull/v1/classifier.proto" ]] || fail "'$source_dir' is not the PointCull source tree"
py=${POINTCULL_EXAMPLES_PYTHON:-/usr/bin/python3}
command -v "$py" >/dev/null || fail "no $py: install Debian's python3"
py_module() {  # module package
  "$py" -c "import $1" 2>/dev/null || fail "$py cannot import $1: install Debian's $2"
}
py_module grpc python3-grpcio
py_module google.protobuf python3-protobuf
command -v protoc >/dev/null || fail "no protoc on PATH: install Debian's protobuf-compiler"
grpc_python_plugin=$(command -v grpc_python_plugin) ||
  fail "no grpc_python_plugin on PATH: install Debian's protobuf-compiler-grpc"
command -v draco_encoder >/dev/null || fail "no draco_encoder on PATH: install Debian's draco"
node=${NODE:-node} npm=${NPM:-npm}
command -v "$node" >/dev/null || fail "no node on PATH: install Debian's nodejs"
command -v "$npm" >/dev/null || fail "no npm on PATH: install Debian's npm"
"$node" -e 'process.exit(Number(process.versions.node.split(".")[0]) >= 18 ? 0 : 1)' ||
  fail "node $("$node" --version) is older than 18 (Debian 12's nodejs is 18)"
command -v timeout >/dev/null || fail "no timeout: install Debian's coreutils"
echo "tools: $("$py" --version), $(protoc --version), grpcio $("$py" -c 'import grpc; print(grpc.__version__)'), protobuf $("$py" -c 'import google.protobuf as p; print(p.__version__)'), node $("$node" --version), npm $("$npm" --version)"

scratch=$(mktemp -d "${TMPDIR:-/tmp}/pointcull-examples.XXXXXX")
server_pid=
cleanup() {
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 "$server_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$scratch"
}
trap cleanup EXIT
server_log_tail() { echo "--- server log (last 20 lines)"; tail -20 "$scratch/server.log" || true; }

# --- the server: port 0 lets it pick a free port, which it writes to --port-file ----------------
# Metrics off: the default :9464 would collide with other servers of the suite.
"$server_bin" --listen 127.0.0.1:0 --port-file "$scratch/port" --metrics-listen= \
  --replica-id examples-test >"$scratch/server.log" 2>&1 &
server_pid=$!
port=
for _ in $(seq 300); do  # up to 30 s: the built-in model loads at start
  kill -0 "$server_pid" 2>/dev/null || { server_log_tail; fail "pointcull-server exited at start"; }
  if [[ -s "$scratch/port" ]]; then
    port=$(head -n1 "$scratch/port" | tr -dc 0-9)
    if [[ -n "$port" ]] && (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then break; fi
  fi
  port=
  sleep 0.1
done
[[ -n "$port" ]] || { server_log_tail; fail "pointcull-server did not accept TCP on its port within 30 s"; }
target=127.0.0.1:$port
echo "server: pid $server_pid on $target"

failures=()

# --- Python: stubs generated now, into scratch ---------------------------------------------------
mkdir -p "$scratch/py"
protoc -I "$source_dir/protos" --python_out="$scratch/py" --grpc_python_out="$scratch/py" \
  --plugin=protoc-gen-grpc_python="$grpc_python_plugin" "$source_dir/protos/pointcull/v1/classifier.proto" ||
  fail "protoc could not generate the Python stubs"
echo "=== python example"
if PYTHONPATH="$scratch/py" PYTHONDONTWRITEBYTECODE=1 timeout 120 \
    "$py" "$source_dir/examples/python/stream_client.py" --target "$target" --robot-id python-example-test \
    >"$scratch/python.out" 2>&1; then
  cat "$scratch/python.out"
  echo "python example: passed"
else
  rc=$?
  cat "$scratch/python.out"
  failures+=("python example exited $rc")
fi

# --- Node: npm ci in a scratch copy (node_modules never lands in the source tree) ---------------
echo "=== node example"
mkdir -p "$scratch/node"
cp "$source_dir/examples/node/package.json" "$source_dir/examples/node/package-lock.json" \
  "$source_dir/examples/node/stream_client.js" "$scratch/node/"
npm_args=(ci --ignore-scripts --no-audit --no-fund --loglevel=error)
if [[ -n "$cache_dir" ]]; then mkdir -p "$cache_dir" && npm_args+=(--cache "$cache_dir/npm-cache"); fi
if ! (cd "$scratch/node" && timeout 600 "$npm" "${npm_args[@]}") >"$scratch/npm.log" 2>&1; then
  cat "$scratch/npm.log"
  failures+=("npm ci for examples/node failed (is https://registry.npmjs.org reachable?)")
elif (cd "$scratch/node" && timeout 120 "$node" stream_client.js --target "$target" --robot-id node-example-test \
        --protos "$source_dir/protos" --write-draco "$scratch/drc") >"$scratch/node.out" 2>&1; then
  cat "$scratch/node.out"
  echo "node example: passed"
else
  rc=$?
  cat "$scratch/node.out"
  failures+=("node example exited $rc")
fi

kill -0 "$server_pid" 2>/dev/null || { server_log_tail; failures+=("pointcull-server died during the examples"); }
if ((${#failures[@]} > 0)); then
  server_log_tail
  for f in "${failures[@]}"; do echo "examples: FAIL: $f"; done
  exit 1
fi
echo "examples: clean"
