#!/usr/bin/env bash
# Install Debian's Fast DDS (eProsima Fast DDS 2.9, the default middleware of ROS 2: libfastrtps-dev,
# libfastcdr-dev) and build the C++ peer tests/ros2/fastdds/peer.cpp against it. Idempotent: the
# packages are installed once (apt-get update first), the peer rebuilt only when its source changes.
# Prints the peer's path. Usage: scripts/fastdds.sh [OUT_DIR]  (default target/fastdds)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out="${1:-$root/target/fastdds}"
src="$root/tests/ros2/fastdds/peer.cpp"
if ! dpkg -s libfastrtps-dev libfastcdr-dev g++ >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >&2
  apt-get install -y -qq --no-install-recommends libfastrtps-dev libfastcdr-dev g++ >&2
fi
mkdir -p "$out"
bin="$out/fastdds_peer"
stamp="$out/.peer.sha256"
want=$(sha256sum "$src" | cut -d' ' -f1)
if [ ! -x "$bin" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  g++ -std=c++17 -O2 -Wall -Wextra -Werror -o "$bin" "$src" -lfastrtps -lfastcdr -lpthread >&2
  echo "$want" > "$stamp"
fi
echo "$bin"
