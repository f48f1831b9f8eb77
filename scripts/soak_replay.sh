#!/bin/bash
# A long replay: replay.launch loops a stereo bag for --minutes into the SLAM (dense map on) and the
# segmentation (kept busy by a subscriber), on a master of its own; every --every seconds it samples
# each node's resident memory (RSS) and the SLAM's pair count and queue from /diagnostics_agg.
# Prints the table, then each node's memory range over the first and the second half of the samples
# (the first excluded: warm-up), and writes the samples as CSV. Memory is flat when the second
# half's range is the first's; a queue that grows means the SLAM is slower than the replay (--rate).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
minutes=30 every=60 rate=1.0 port=11511
bag="$here/data/demo_sequence/sequence.bag"
out="$here/.ws/bench/soak_replay"
usage() {
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
  echo "usage: $0 [--minutes N (30)] [--every S (60)] [--rate R (1.0)] [--bag FILE (data/demo_sequence)] [--out DIR] [--port P (11511)]"
}
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --every) every=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --bag) bag=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak_replay.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[ -f "$bag" ] || { echo "soak_replay.sh: no bag at $bag (make demo renders data/demo_sequence)" >&2; exit 1; }
export PATH="/usr/bin:/bin:$PATH"
set +u  # ROS's setup scripts read unset variables
# shellcheck disable=SC1091
source "$here/.ws/devel/setup.bash"
set -u
export ROS_MASTER_URI="http://localhost:$port" ROS_HOSTNAME=localhost
mkdir -p "$out"
log="$out/launch.log" csv="$out/memory.csv"
roslaunch -p "$port" planetary_perception replay.launch bag:="$bag" loop:=true rate:="$rate" >"$log" 2>&1 &
launch_pid=$!
hz_pid=""
cleanup() {
  [ -n "$hz_pid" ] && kill "$hz_pid" 2>/dev/null || true
  kill -INT "$launch_pid" 2>/dev/null || true
  wait "$launch_pid" 2>/dev/null || true
}
trap cleanup EXIT

nodes="stereo_slam fetch_camera/left/segmentation/segmentation diagnostic_aggregator player"
# The pid from the node itself (through this master), not by name: other ROS systems may run here.
pid_of() { timeout 10 rosnode info "/$1" 2>/dev/null | awk '/^Pid:/ {print $2}' || true; }
for _ in $(seq 60); do [ -n "$(pid_of stereo_slam)" ] && [ -n "$(pid_of fetch_camera/left/segmentation/segmentation)" ] && break; sleep 1; done
[ -n "$(pid_of stereo_slam)" ] || { echo "soak_replay.sh: the replay did not start (see $log)" >&2; tail -n 20 "$log" >&2; exit 1; }
rostopic hz /fetch_camera/left/segmentation/labels >/dev/null 2>&1 &
hz_pid=$!

diag() {  # "pairs processed;queue length" of the SLAM's status in the latest /diagnostics_agg
  local text
  text=$(timeout 5 rostopic echo -n 1 /diagnostics_agg 2>/dev/null || true)
  awk '/name: / {s = index($0, "Stereo SLAM/") > 0}
    s && /key: "pairs processed"/ {getline; gsub(/[^0-9]/, ""); p = $0}
    s && /key: "queue length"/ {getline; gsub(/[^0-9]/, ""); q = $0}
    END {print (p == "" ? "-" : p) ";" (q == "" ? "-" : q)}' <<<"$text"
}
echo "minute,$(for n in $nodes; do printf '%s_rss_mb,' "${n##*/}"; done)slam_pairs_processed,slam_queue" >"$csv"
printf '%7s' minute; for n in $nodes; do printf ' %22s' "${n##*/} [MB]"; done; printf ' %16s %6s\n' "pairs processed" queue
samples=$(( minutes * 60 / every ))
for i in $(seq 0 "$samples"); do
  [ "$i" -gt 0 ] && sleep "$every"
  kill -0 "$launch_pid" 2>/dev/null || { echo "soak_replay.sh: the launch ended early (see $log)" >&2; tail -n 20 "$log" >&2; exit 1; }
  row=$(awk -v s=$(( i * every )) 'BEGIN {printf "%.1f", s / 60}')
  printf '%7s' "$row"
  for n in $nodes; do
    pid=$(pid_of "$n"); kb=$( [ -n "$pid" ] && ps -o rss= -p "$pid" | tr -d ' ' || echo "")
    mb=$( [ -n "$kb" ] && awk -v k="$kb" 'BEGIN {printf "%.1f", k / 1024}' || echo "-")
    printf ' %22s' "$mb"; row="$row,$mb"
  done
  d=$(diag); printf ' %16s %6s\n' "${d%;*}" "${d#*;}"; echo "$row,${d%;*},${d#*;}" >>"$csv"
done

# A pass of the bag builds a map and frees it at the loop, so memory rises and falls within each pass:
# flat means the range over the second half of the samples (warm-up excluded) is that of the first.
summarise() {
  awk -F, -v names="$nodes" 'NR > 2 {rows[++n] = $0} END {
    if (n < 2) { print "too few samples for halves"; exit }
    k = split(names, nm, " "); h = int(n / 2)
    printf "%-22s %21s %21s %10s %10s\n", "node [MB]", "first half min..max", "second half min..max", "min diff", "max diff"
    for (i = 1; i <= k; ++i) {
      for (half = 0; half < 2; ++half) { lo[half] = 1e18; hi[half] = -1e18 }
      for (r = 1; r <= n; ++r) {
        split(rows[r], f, ","); v = f[i + 1]; if (v == "-") continue; half = (r > h)
        if (v + 0 < lo[half]) lo[half] = v + 0; if (v + 0 > hi[half]) hi[half] = v + 0
      }
      c = split(nm[i], part, "/")
      printf "%-22s %10.1f..%-10.1f %10.1f..%-10.1f %+10.1f %+10.1f\n", part[c], lo[0], hi[0], lo[1], hi[1], lo[1] - lo[0], hi[1] - hi[0]
    }
  }' "$csv"
}
summarise
echo "samples: $csv"
