#!/usr/bin/env bash
# A local sharded rtfgo cluster on loopback (docs/deploy.md): a PostgreSQL
# (a private cluster in the state directory, Debian's postgresql, or one
# given with --store), N rtfgo-server shards on it (owner ids s0..sN-1) and
# nginx in front with deploy/nginx/rtfgo.conf.
#
#   deploy/cluster.sh up [--servers N] [--port P] [--store URI]   start; the last line is the URL
#   deploy/cluster.sh down                                        stop everything, remove the state
#   deploy/cluster.sh run  [same options]                         up, wait for Ctrl-C (or SIGTERM), down
#   deploy/cluster.sh kill I                                      kill -9 shard I (a crash, for drills)
#
# Binaries from $RTFGO_BUILD_DIR (default build/); state (data, sockets,
# logs, pids) in $RTFGO_CLUSTER_DIR (default /tmp/rtfgo-cluster-$USER).
# Shards listen on P+1..P+N (P default 8080, the front door). Loopback only.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build=${RTFGO_BUILD_DIR:-$root/build}
state=${RTFGO_CLUSTER_DIR:-/tmp/rtfgo-cluster-${USER:-$(id -un)}}
servers=3 port=8080 store="" lease_s=${RTFGO_LEASE_S:-3}

die() { echo "cluster.sh: $*" >&2; exit 1; }

parse() {
  while [ $# -gt 0 ]; do
    case "$1" in
      --servers) servers=$2; shift 2 ;;
      --port) port=$2; shift 2 ;;
      --store) store=$2; shift 2 ;;
      *) die "unknown option '$1' (see the header of $0)" ;;
    esac
  done
  [[ "$servers" =~ ^[1-9][0-9]?$ ]] || die "--servers wants 1..99"
  [[ "$port" =~ ^[0-9]+$ ]] || die "--port wants a number"
}

# PostgreSQL refuses to run as root: as root, its commands run as `postgres`.
as_pg() {
  if [ "$(id -u)" = 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}

pg_bindir() {
  local d
  d=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
  [ -n "${RTFGO_PG_BINDIR:-}" ] && d=$RTFGO_PG_BINDIR
  [ -x "$d/initdb" ] || die "no PostgreSQL server binaries (install the Debian package postgresql, or give --store)"
  echo "$d"
}

wait_http() {  # URL, seconds
  local i
  for ((i = 0; i < $2 * 10; i++)); do
    curl -fsS -o /dev/null "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

up() {
  [ -e "$state/pids" ] && die "a cluster runs already ($state); 'down' first"
  command -v nginx >/dev/null || [ -x /usr/sbin/nginx ] || die "no nginx (install the Debian package nginx)"
  [ -x "$build/rtfgo-server" ] || die "no $build/rtfgo-server (build it, or set RTFGO_BUILD_DIR)"
  mkdir -p "$state/logs"
  : > "$state/pids"
  if [ -z "$store" ]; then
    local bin pgport=$((port + 100))
    bin=$(pg_bindir)
    mkdir -p "$state/pg"
    [ "$(id -u)" = 0 ] && chown postgres: "$state/pg"
    as_pg "$bin/initdb" -D "$state/pg/data" -U postgres -A trust >"$state/logs/initdb.log" 2>&1 ||
      die "initdb failed: $state/logs/initdb.log"
    as_pg "$bin/pg_ctl" -D "$state/pg/data" -l "$state/pg/postgres.log" -w \
      -o "-k $state/pg -p $pgport -c listen_addresses=" start >/dev/null || die "postgres did not start"
    echo "pg $bin" >> "$state/pids"
    as_pg "$bin/psql" -X -q -h "$state/pg" -p "$pgport" -U postgres -c "CREATE DATABASE rtfgo" postgres
    store="postgresql:///rtfgo?host=$state/pg&port=$pgport&user=postgres"
  fi
  echo "$store" > "$state/store"
  local i upstreams=""
  for ((i = 0; i < servers; i++)); do
    "$build/rtfgo-server" --http-port $((port + 1 + i)) --data-dir none --store "$store" --store-owner "s$i" \
      --store-lease-s "$lease_s" >"$state/logs/s$i.out" 2>"$state/logs/s$i.log" &
    echo "shard $! $i" >> "$state/pids"
    upstreams+="    server 127.0.0.1:$((port + 1 + i)) max_fails=1 fail_timeout=5s;\n"
  done
  for ((i = 0; i < servers; i++)); do
    wait_http "http://127.0.0.1:$((port + 1 + i))/readyz" 30 || die "shard s$i not ready: $state/logs/s$i.log"
  done
  mkdir -p "$state/nginx"
  # The shipped site with this cluster's shards and front door.
  awk -v ups="$upstreams" -v port="$port" '
    /# shards end/ { skip = 0 }
    skip { next }
    /listen .*front door/ { print "    listen 127.0.0.1:" port ";  # the front door"; next }
    { print }
    /# shards begin/ { printf "%s", ups; skip = 1 }
  ' "$here/nginx/rtfgo.conf" > "$state/nginx/rtfgo.conf"
  {
    [ "$(id -u)" = 0 ] && echo "user root;"
    echo "daemon off; worker_processes 1; pid $state/nginx/nginx.pid; error_log $state/logs/nginx.log warn;"
    echo "events { worker_connections 4096; }"
    echo "http { access_log off; client_body_temp_path $state/nginx/body; proxy_temp_path $state/nginx/proxy;"
    echo "  fastcgi_temp_path $state/nginx/f; uwsgi_temp_path $state/nginx/u; scgi_temp_path $state/nginx/s;"
    echo "  include $state/nginx/rtfgo.conf; }"
  } > "$state/nginx/nginx.conf"
  local nginx_bin
  nginx_bin=$(command -v nginx || echo /usr/sbin/nginx)
  "$nginx_bin" -p "$state/nginx" -c "$state/nginx/nginx.conf" -e "$state/logs/nginx.log" \
    >>"$state/logs/nginx.log" 2>&1 &
  echo "nginx $!" >> "$state/pids"
  wait_http "http://127.0.0.1:$port/healthz" 10 || die "nginx did not answer: $state/logs/nginx.log"
  echo "http://127.0.0.1:$port"
}

down() {
  [ -e "$state/pids" ] || { rm -rf "$state"; return 0; }
  local kind pid rest
  # nginx first (no new requests), then the shards (SIGTERM: they finish
  # their sessions and release their leases), then the database.
  for kind_wanted in nginx shard; do
    while read -r kind pid rest; do
      [ "$kind" = "$kind_wanted" ] && kill "$pid" 2>/dev/null || true
    done < "$state/pids"
    while read -r kind pid rest; do
      if [ "$kind" = "$kind_wanted" ]; then
        for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
      fi
    done < "$state/pids"
  done
  while read -r kind pid rest; do
    [ "$kind" = pg ] && as_pg "$pid/pg_ctl" -D "$state/pg/data" -m fast -w stop >/dev/null 2>&1 || true
  done < "$state/pids"
  rm -rf "$state"
}

kill_shard() {
  local kind pid i
  [ -e "$state/pids" ] || die "no cluster runs ($state)"
  while read -r kind pid i; do
    if [ "$kind" = shard ] && [ "$i" = "$1" ]; then kill -9 "$pid"; echo "killed shard s$1 (pid $pid)"; return 0; fi
  done < "$state/pids"
  die "no shard $1"
}

cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
  up) parse "$@"; up ;;
  down) down ;;
  run)
    parse "$@"
    trap down EXIT
    trap 'exit 0' INT TERM
    up
    while sleep 3600; do :; done
    ;;
  kill) [ $# = 1 ] || die "kill wants a shard index"; kill_shard "$1" ;;
  *) die "usage: $0 up|down|run|kill (see the header)" ;;
esac
