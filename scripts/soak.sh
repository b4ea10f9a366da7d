#!/usr/bin/env bash
# Soak: one pointcull-server, SESSIONS robots at FPS frames/s each for SECONDS (pointcull-load
# --strict: no error, every frame answered), the server's resident memory and open file
# descriptors sampled every INTERVAL seconds. Fails when, after the first WARMUP seconds, RSS grows
# by 5 % or more over its post-warm-up baseline, or the descriptor count rises above its baseline.
#   scripts/soak.sh [SECONDS=600] [SESSIONS=20] [FPS=5]
# Env: POINTCULL_BUILD_DIR (default build), SOAK_FPS (when FPS is not given), SOAK_INTERVAL (10), SOAK_WARMUP (60, capped at a fifth
# of the run), SOAK_RSS_LIMIT_PERCENT (5), SOAK_DRAIN_SECONDS (5: how long the last answers may take).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
sessions=${2:-20}
fps=${3:-${SOAK_FPS:-5}}
build_dir=${POINTCULL_BUILD_DIR:-build}
interval=${SOAK_INTERVAL:-10}
warmup=${SOAK_WARMUP:-60}
limit=${SOAK_RSS_LIMIT_PERCENT:-5}
if ((warmup * 5 > seconds)); then warmup=$((seconds / 5)); fi
work=$(mktemp -d)
server_pid=""
cleanup() {
  if [[ -n "$server_pid" ]]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
"$build_dir/service/pointcull-server" --listen=127.0.0.1:0 --metrics-listen= --port-file="$work/port" \
  >"$work/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 100); do [[ -s "$work/port" ]] && break; sleep 0.1; done
[[ -s "$work/port" ]] || { echo "soak: server did not start"; cat "$work/server.log"; exit 1; }
port=$(head -n1 "$work/port")

rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$server_pid/status"; }
fds() { find "/proc/$server_pid/fd" -mindepth 1 -maxdepth 1 | wc -l; }

"$build_dir/tools/pointcull-load" --target "127.0.0.1:$port" --sessions "$sessions" --fps "$fps" \
  --seconds "$seconds" --drain-seconds "${SOAK_DRAIN_SECONDS:-5}" --strict >"$work/load.log" 2>&1 &
load_pid=$!
echo "soak: $sessions sessions x $fps frames/s for $seconds s against 127.0.0.1:$port (warm-up $warmup s)"
printf '%8s %10s %6s\n' "t_s" "rss_kB" "fds"
start=$(date +%s)
base_rss="" base_fds="" max_rss=0 max_fds=0
while kill -0 "$load_pid" 2>/dev/null; do
  sleep "$interval"
  kill -0 "$server_pid" 2>/dev/null || { echo "soak: the server died"; cat "$work/server.log"; exit 1; }
  t=$(($(date +%s) - start))
  r=$(rss_kb) f=$(fds)
  printf '%8d %10d %6d\n' "$t" "$r" "$f"
  if ((t >= warmup)); then
    [[ -z "$base_rss" ]] && base_rss=$r base_fds=$f
    ((r > max_rss)) && max_rss=$r
    ((f > max_fds)) && max_fds=$f
  fi
done
load_status=0
wait "$load_pid" || load_status=$?
cat "$work/load.log"
status=0
if ((load_status != 0)); then echo "soak: FAILED: errors or unanswered frames (pointcull-load --strict)"; status=1; fi
if [[ -z "$base_rss" ]]; then echo "soak: FAILED: no sample after the warm-up"; exit 1; fi
growth=$(awk -v a="$base_rss" -v b="$max_rss" 'BEGIN {printf "%.2f", 100 * (b - a) / a}')
echo "soak: RSS after warm-up $base_rss kB, peak $max_rss kB (+$growth %); fds after warm-up $base_fds, peak $max_fds"
if awk -v g="$growth" -v l="$limit" 'BEGIN {exit !(g >= l)}'; then
  echo "soak: FAILED: RSS grew $growth % (limit $limit %)"; status=1
fi
if ((max_fds > base_fds)); then echo "soak: FAILED: file descriptors grew $base_fds -> $max_fds"; status=1; fi
((status == 0)) && echo "soak: clean"
exit $status
