#!/usr/bin/env bash
# The README main job: start rtfgo-server on a free loopback port, stream the
# bundled dataset (tests/data/drive-0708, RTK GNSS with eleven 15 s outages) to it
# with rtfgo-stream as one vehicle, print the accuracy table of the real-time
# and smoothed trajectories, and stop the server (also on error or Ctrl-C).
#
#   bash deploy/demo.sh [--dds] [rtfgo-stream flags...]
#
# --dds         serve and stream over Cyclone DDS (loopback only) instead of HTTP
# other flags   passed to rtfgo-stream, e.g. --speed 1 (real time, ~9 min),
#               --json, --quiet, --tau 5
# Environment:  RTFGO_BUILD (default ./build), RTFGO_DEMO_OUT (default
#               ${TMPDIR:-/tmp}/rtfgo-demo: trajectories, figures, server log).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(realpath -m "${RTFGO_BUILD:-$root/build}")"
out="$(realpath -m "${RTFGO_DEMO_OUT:-${TMPDIR:-/tmp}/rtfgo-demo}")"
cd "$root"  # relative paths: the tables are titled as rtfgo-replay's
data="tests/data/drive-0708"

server_dds=off
if [ "${1:-}" = "--dds" ]; then
  server_dds=on
  shift
fi
for exe in rtfgo-server rtfgo-stream; do
  if [ ! -x "$build/$exe" ]; then
    echo "demo: $build/$exe is missing: run 'bash .ci/setup' first" >&2
    exit 1
  fi
done
mkdir -p "$out"
log="$out/server.log"

# Port 0: the server takes a free port and logs it ("event":"http_listening").
# Memory only (--data-dir none): the demo's session is deleted at its end anyway.
"$build/rtfgo-server" --http-host 127.0.0.1 --http-port 0 --dds "$server_dds" --log-level warn --data-dir none \
  >"$out/server.out" 2>"$log" &
server_pid=$!
cleanup() {
  if kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

port=""
for _ in $(seq 1 100); do
  port="$(grep -ho 'listening http://127\.0\.0\.1:[0-9]*' "$out/server.out" "$log" 2>/dev/null | head -n1 | sed 's/.*://' || true)"
  [ -n "$port" ] && break
  if ! kill -0 "$server_pid" 2>/dev/null; then
    echo "demo: rtfgo-server exited early; its log ($log):" >&2
    cat "$log" >&2
    exit 1
  fi
  sleep 0.1
done
if [ -z "$port" ]; then
  echo "demo: rtfgo-server did not report its port within 10 s (log: $log)" >&2
  exit 1
fi
if [ "$server_dds" = on ]; then
  # Sessions, ingest and trajectories over DDS domain 0; HTTP stays up for health checks.
  transport=(--dds)
else
  transport=(--url "http://127.0.0.1:$port")
fi
echo "demo: rtfgo-server on 127.0.0.1:$port (DDS $server_dds), outputs in $out" >&2

"$build/rtfgo-stream" "${transport[@]}" \
  --dataset "$data" --gnss "$data/gnss_coast.pos" \
  --config config/estimator.json --max-propagation 15 \
  --vehicle drive-0708 \
  --out "$out/realtime.pos" --out "$out/realtime.geojson" --smoothed-out "$out/smoothed.pos" \
  --plot "$out/plots" "$@"
