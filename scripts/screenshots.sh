#!/usr/bin/env bash
# rviz screenshots of the demo (`make screenshots`): runs demo.launch without an rviz of its own on a
# master of its own, under virtual X servers (Xvfb, Mesa's software OpenGL), and writes the screen of
# each view as OUT_DIR/rviz_<view>.png (default docs/): the suite (rviz/suite.rviz) and each node's
# rviz/<node>.rviz. The SLAM's and the toolpoint servo's views open at the start, since their data
# comes once (the SLAM replays its sequence under /slam_demo, with its own tf tree; the servo runs
# demo_report's goal); the others open one after the other once demo_report printed "demo: OK".
# Everything it started (roslaunch with its master and nodes, rviz, Xvfb) is stopped on exit.
#
#   scripts/screenshots.sh [OUT_DIR]
#
# Environment: SCREENSHOTS_PORT (ROS master port, default 11433, away from the default 11311 of
# tests), SCREENSHOTS_SETTLE_S (seconds each later view gets for its data once rviz is started,
# default 12, plus 28 s for the skyline's images: a localization every 5 s, which takes up to 30 s
# when the CPU is short), SCREENSHOTS_WIDTH (PNG width, default 1280), SCREENSHOTS_LAUNCH (the launch
# file, default the package's demo.launch), SCREENSHOTS_TRIES (runs of the demo before giving up,
# default 2), SCREENSHOTS_KEEP (set: keep the temporary folder with the logs and screen dumps).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(mkdir -p "${1:-$root/docs}" && cd "${1:-$root/docs}" && pwd)
ws=$root/.ws
port=${SCREENSHOTS_PORT:-11433}
settle_s=${SCREENSHOTS_SETTLE_S:-12}
png_width=${SCREENSHOTS_WIDTH:-1280}
screen=1600x1000x24  # the views' Window Geometry
demo_timeout_s=400
tries=${SCREENSHOTS_TRIES:-2}

# Debian's ROS python modules: its python3 first (not a pyenv one), no user site.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH PYTHONNOUSERSITE=1
unset PYTHONPATH PYTHONHOME
[ -f "$ws/devel/setup.bash" ] || { echo "screenshots: no $ws/devel/setup.bash: make build first" >&2; exit 1; }
set +u
# shellcheck disable=SC1091
source "$ws/devel/setup.bash"
set -u
[ -n "${ROS_IP:-}" ] || export ROS_HOSTNAME=${ROS_HOSTNAME:-localhost}
export ROS_MASTER_URI=http://localhost:$port
export LIBGL_ALWAYS_SOFTWARE=1 QT_X11_NO_MITSHM=1
launch=${SCREENSHOTS_LAUNCH:-$(rospack find planetary_perception)/launch/demo.launch}
for tool in Xvfb xwd rviz roslaunch; do
  command -v "$tool" >/dev/null || { echo "screenshots: no '$tool' (make deps installs it)" >&2; exit 1; }
done

tmp=$(mktemp -d /tmp/pp_screenshots.XXXXXX)
launch_pid="" xvfb_pids=() rviz_pids=()
start=$(date +%s)
log() { echo "screenshots [$(($(date +%s) - start)) s]: $*"; }

# Stops a process by its id: the signal, then TERM and KILL if it is still there after a grace time.
# A negative id is a process group (roslaunch's: it, the master and the nodes).
stop() {
  local id=$1 sig=$2 grace=$3 t
  kill "-$sig" -- "$id" 2>/dev/null || return 0
  for ((t = 0; t < grace * 10; t++)); do kill -0 -- "$id" 2>/dev/null || return 0; sleep 0.1; done
  kill -TERM -- "$id" 2>/dev/null || return 0
  sleep 2
  kill -KILL -- "$id" 2>/dev/null || true
}
cleanup() {
  local p
  for p in "${rviz_pids[@]}"; do stop "$p" INT 5; done
  # As Ctrl-C does: SIGINT to roslaunch's process group.
  [ -z "$launch_pid" ] || stop "-$launch_pid" INT 30
  for p in "${xvfb_pids[@]}"; do stop "$p" TERM 5; done
  wait 2>/dev/null || true
  [ -n "${SCREENSHOTS_KEEP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

# A virtual screen, its display number in display[$1] (Xvfb picks a free one).
declare -A display
start_xvfb() {
  local file=$tmp/xvfb_$1 d="" t
  : >"$file"
  nice -n 19 Xvfb -displayfd 9 -screen 0 "$screen" -nolisten tcp -noreset 9>"$file" >"$tmp/xvfb_$1.log" 2>&1 &
  xvfb_pids+=($!)
  for ((t = 0; t < 100; t++)); do
    d=$(tr -dc 0-9 <"$file")
    [ -n "$d" ] && { display[$1]=$d; return 0; }
    sleep 0.1
  done
  echo "screenshots: Xvfb did not start: $(cat "$tmp/xvfb_$1.log")" >&2
  exit 1
}

# rviz with rviz/<view>.rviz on display[$2], drawing $3 frames a second with $4 threads of Mesa's
# llvmpipe. Software OpenGL takes CPU from the demo (whose toolpoint servo, starved, finds the tf of
# its image's stamp gone): rviz and Xvfb run at the lowest priority, and the views open while the
# demo runs draw one frame a second on one core. Further arguments go to rviz (a namespace, remappings).
declare -A rviz_pid
start_rviz() {
  local view=$1 screen_name=$2 fps=$3 threads=$4
  shift 4
  sed "s/^    Frame Rate: .*/    Frame Rate: $fps/" "$root/rviz/$view.rviz" >"$tmp/$view.rviz"
  DISPLAY=:${display[$screen_name]} LP_NUM_THREADS=$threads nice -n 19 rviz -d "$tmp/$view.rviz" \
    __name:=screenshots_rviz_"$view" "$@" >"$tmp/rviz_$view.log" 2>&1 &
  rviz_pid[$view]=$!
  rviz_pids+=($!)
}

# The screen of rviz's display as rviz_<view>.png (into OUT_DIR when all are taken); that rviz is
# stopped once it is taken.
shot() {
  local view=$1 screen_name=$2 pid=${rviz_pid[$1]}
  kill -0 "$pid" 2>/dev/null || { echo "screenshots: rviz for $view died:" >&2; tail -n 20 "$tmp/rviz_$view.log" >&2; exit 1; }
  xwd -root -silent -display ":${display[$screen_name]}" >"$tmp/$view.xwd"
  stop "$pid" INT 3
  nice -n 19 python3 "$root/scripts/xwd_to_png.py" "$tmp/$view.xwd" "$tmp/rviz_$view.png" --width "$png_width" \
    --colors 256
  log "rviz_$view.png ($(($(stat -c %s "$tmp/rviz_$view.png") / 1024)) KB)"
}

# Three screens: one each for the two views opened at the start, one for the others in turn.
start_xvfb a
start_xvfb b
start_xvfb c
log "Xvfb on :${display[a]}, :${display[b]}, :${display[c]} ($screen); the demo on port $port"

# One run of the demo with the two views whose data comes once (opened before it does); the SLAM's
# view is taken when the SLAM is done: its replay has ended and the node has stopped working (CPU
# time per second under 0.1 s, twice). True when demo_report printed "demo: OK".
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0; }
run_demo() {
  local t idle=0 last=0 now slam_pid
  setsid roslaunch -p "$port" "$launch" rviz:=false >"$tmp/demo.log" 2>&1 &
  launch_pid=$!
  for ((t = 0; t < 300; t++)); do
    rostopic list >/dev/null 2>&1 && break
    kill -0 "$launch_pid" 2>/dev/null || return 1
    sleep 0.2
  done
  start_rviz stereo_slam b 1 1 __ns:=/slam_demo /tf:=/slam_demo/tf /tf_static:=/slam_demo/tf_static
  start_rviz toolpoint_servo c 1 1
  log "demo started"
  for ((t = 0; t < demo_timeout_s && idle < 2; t++)); do
    kill -0 "$launch_pid" 2>/dev/null || break
    grep -qE '^demo: (OK|FAILED)' "$tmp/demo.log" && break
    sleep 1
    grep -qE 'slam_demo/player-[0-9]+\] process has finished' "$tmp/demo.log" || continue
    slam_pid=$(sed -n 's/.*process\[slam_demo\/stereo_slam-[0-9]*\]: started with pid \[\([0-9]*\)\].*/\1/p' "$tmp/demo.log")
    [ -n "$slam_pid" ] || break
    now=$(cpu_ticks "$slam_pid")
    if ((now - last < $(getconf CLK_TCK) / 10)); then idle=$((idle + 1)); else idle=0; fi
    last=$now
  done
  sleep 2
  shot stereo_slam b
  log "waiting for demo_report's result"
  for ((t = 0; t < demo_timeout_s; t++)); do
    grep -qE '^demo: (OK|FAILED)' "$tmp/demo.log" && break
    kill -0 "$launch_pid" 2>/dev/null || break
    sleep 1
  done
  grep -q '^demo: OK' "$tmp/demo.log"
}

# The toolpoint servo can fail when the CPU is short (other work on the machine): one more try.
for ((try = 1; ; try++)); do
  run_demo && break
  echo "screenshots: the demo did not complete (no 'demo: OK' within $demo_timeout_s s):" >&2
  tail -n 40 "$tmp/demo.log" >&2
  stop "${rviz_pid[toolpoint_servo]}" INT 3
  stop "-$launch_pid" INT 30
  launch_pid=""
  ((try < tries)) || exit 1
  log "trying again ($((try + 1)) of $tries)"
done
log "demo: OK"
sleep 2
shot toolpoint_servo c

# The others in turn (together they would share the two cores: slower); the skyline's images come
# with each localization.
for view in suite depot_publisher rover_frames segmentation tube_localization skyline_localization; do
  start_rviz "$view" a 5 2
  case $view in suite | skyline_localization) sleep $((settle_s + 28)) ;; *) sleep "$settle_s" ;; esac
  shot "$view" a
done
cp "$tmp"/rviz_*.png "$out/"
log "done: $(cd "$tmp" && echo rviz_*.png) in $out"
