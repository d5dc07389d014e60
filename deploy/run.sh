#!/usr/bin/env bash
# The README's main job: a whole simulated mission with the operator's
# dashboard. Installs what is missing, builds sightline-server and
# sightline-sim, starts the server on a fresh mission database, then the
# simulated team on DDS (loopback only, deploy/cyclonedds/loopback.xml),
# prints the dashboard's URL and token, and runs until Ctrl-C.
#
#   ./deploy/run.sh [--world garage|building|mine|office|FILE] [--team ugv:5,uav:2]
#                   [--speed 1] [--port 8080] [--duration 7200] [--seed 1]
#                   [--domain 42] [--out out]
#
# --world    garage: the real parking garage (tests/data/worlds); building,
#            mine, office: generated (seeded by --seed); or a mesh file.
# --team     the paper's team of 5 UGVs and 2 UAVs by default.
# --speed    simulated seconds per wall second (the machine may manage less).
# --duration simulated seconds; the server keeps serving after the team stops.
set -euo pipefail

world=garage team=ugv:5,uav:2 speed=1 port=8080 duration=7200 seed=1 domain=42 out=out
usage() { sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; }
# Paths given relative to where the command was typed.
absolute() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
while [ $# -gt 0 ]; do
  if [ "$1" != -h ] && [ "$1" != --help ] && [ $# -lt 2 ]; then
    echo "run.sh: $1 needs a value (see --help)" >&2
    exit 2
  fi
  case "$1" in
    --world) world=$2 ;;
    --team) team=$2 ;;
    --speed) speed=$2 ;;
    --port) port=$2 ;;
    --duration) duration=$2 ;;
    --seed) seed=$2 ;;
    --domain) domain=$2 ;;
    --out) out=$(absolute "$2") ;;
    -h | --help) usage && exit 0 ;;
    *) echo "run.sh: unknown option '$1' (see --help)" >&2 && exit 2 ;;
  esac
  shift 2
done

world_args=(--world "$world" --seed "$seed")
case "$world" in
  garage) world_args=(--world tests/data/worlds/parking_garage.dae) ;;
  building | mine | office) ;;
  *)
    world_args=(--world "$(absolute "$world")")
    [ -f "${world_args[1]}" ] || { echo "run.sh: no world '$world'" >&2 && exit 2; }
    ;;
esac
[ "$out" = out ] && out="$PWD/out"
cd "$(dirname "$0")/.."

./deploy/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$(nproc 2>/dev/null || echo 2)" --target sightline-server sightline-sim

mkdir -p "$out"
db="$out/mission-$(date +%Y%m%d-%H%M%S).db"
# A fresh token per mission, handed over in the environment (not visible in ps).
token=$(od -An -tx1 -N16 /dev/urandom | tr -d ' \n')
server_log="$out/server.log" sim_log="$out/sim.log"

pids=()
# Stops the children (TERM, then KILL after 20 s) and exits with `rc`.
stop() {
  local rc=$1
  trap - INT TERM HUP EXIT
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for _ in $(seq 200); do
    local alive=false
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=true; done
    $alive || break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  echo "stopped; the mission is in $db"
  exit "$rc"
}
trap 'stop 130' INT
trap 'stop 143' TERM
trap 'stop 129' HUP
trap 'stop $?' EXIT

server_out="$out/server.out"
SIGHTLINE_TOKEN=$token ./build/server/sightline-server --db "$db" --domain "$domain" \
  --http-port "$port" --progress >"$server_out" 2>"$server_log" &
pids+=($!)
# Until it says "ready" (or exits, e.g. the port is taken), 60 s at most.
for _ in $(seq 600); do
  grep -qx ready "$server_out" 2>/dev/null && break
  kill -0 "${pids[0]}" 2>/dev/null || break
  sleep 0.1
done
if ! grep -qx ready "$server_out" 2>/dev/null; then
  echo "run.sh: sightline-server did not start:" >&2
  tail -5 "$server_log" >&2
  exit 1
fi

./build/tools/sightline-sim run "${world_args[@]}" --agents "$team" --duration "$duration" \
  --realtime "$speed" --domain "$domain" --no-progress >"$sim_log" 2>&1 &
pids+=($!)

cat <<EOF

Sightline: a simulated mission in '$world' with $team at ${speed}x
  dashboard  http://127.0.0.1:$port/#token=$token
  token      $token
  database   $db
  logs       $server_log, $sim_log
The team appears once the simulator has analysed the world (about 30 s for
the garage). Ctrl-C stops the mission.
EOF
wait "${pids[1]}" || echo "sightline-sim ended with an error (see $sim_log)"
echo "the team's run is over; the server keeps serving until Ctrl-C"
wait "${pids[0]}"  # returns only if the server ends by itself: a failure
echo "sightline-server ended (see $server_log)" >&2
exit 1
