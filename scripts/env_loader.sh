#!/bin/sh
# roslaunch's env-loader for a second computer (pipeline.launch's compute machine): roslaunch runs
# this over ssh with the node's command line as arguments. It sets up this checkout's workspace,
# then runs the command. The checkout must be built there (make build) at the path the launch file names.
# ROS_HOSTNAME (or ROS_IP) must be the name the other computers reach this one by; without either,
# the host name is used.
here=$(cd "$(dirname "$0")/.." && pwd)
export PATH="/usr/bin:/bin:$PATH"
if [ ! -f "$here/.ws/devel/setup.sh" ]; then
  echo "env_loader.sh: no workspace at $here/.ws (run make build in $here on $(hostname))" >&2
  exit 1
fi
. "$here/.ws/devel/setup.sh"
[ -n "$ROS_HOSTNAME" ] || [ -n "$ROS_IP" ] || export ROS_HOSTNAME="$(hostname)"
exec "$@"
