#!/usr/bin/env bash
# The ROS 2 link against an independent DDS (Cyclone DDS via PyPI cyclonedds) in a private network
# namespace: no DDS traffic leaves the machine. Usage: interop.sh LINK_CHECK_BINARY PYTHON
set -euo pipefail
bin="$1"; python="$2"; here=$(cd "$(dirname "$0")" && pwd)
run() {
  ip link set lo up multicast on
  "$python" "$here/robot_peer.py" --seconds 7 & peer=$!
  "$bin" --seconds 6 --config "$here/link.ron" & link=$!
  rc=0
  wait "$link" || rc=1
  wait "$peer" || rc=1
  exit $rc
}
export -f run
export bin python here
exec unshare -n bash -c run
