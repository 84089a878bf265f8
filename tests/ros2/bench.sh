#!/usr/bin/env bash
# The ROS 2 benchmarks (BENCHMARKS.md), on loopback in a private network namespace:
#  0. the machine's own stalls: the control loop's timer with no work for 60 s (timer_baseline);
#  1. 60 s of `mocaman run --backend ros2` (1 kHz timer) against a peer publishing at 1 kHz:
#     cycles, missed cycles, start lateness, wrench-to-torque latency, commands received;
#  2. the round trip of one joint state to its torque command: through mocaman (trigger
#     JointStates: one full control cycle) and through the echo example (the same link, no
#     control), side by side; their ratio is mocaman's cost over the transport.
# Usage: bench.sh TARGET_DIR PYTHON   (a release build: cargo build --release --bin mocaman -p mocaman-ros2 --examples)
set -euo pipefail
bin=$(cd "$1" && pwd); python="$2"; here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
run() {
  set -euo pipefail
  ip link set lo up multicast on
  cd "$root"
  rm -rf /tmp/mocaman-bench-bag /tmp/mocaman-bench-bag2
  echo "--- 0. the machine: the same 1 kHz timer with no work, 60 s, SCHED_FIFO 80"
  "$bin/examples/timer_baseline" --seconds 60 --fifo 80
  echo "--- 1. 60 s at 1 kHz (trigger Timer)"
  chrt -f 70 "$python" "$here/rate_peer.py" --rate-s 63 & peer=$!
  sleep 1
  "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config "$here/bench_timer.ron" --duration-s 60 --out /tmp/mocaman-bench-bag || true
  wait $peer
  echo "--- 2. round trips: echo (the link alone), then mocaman (a full control cycle)"
  "$bin/examples/echo" --seconds 25 & e=$!
  sleep 1
  "$python" "$here/rate_peer.py" --pingpong 5000
  wait $e
  "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config "$here/carry.ron" --duration-s 1000 --out /tmp/mocaman-bench-bag2 > /tmp/mocaman-bench-pp.txt 2>&1 & m=$!
  sleep 1
  "$python" "$here/rate_peer.py" --pingpong 5000
  kill -INT $m; wait $m || true
  grep -E "latency|cycle time" /tmp/mocaman-bench-pp.txt
}
export -f run
export bin python here root
exec unshare -n bash -c run
