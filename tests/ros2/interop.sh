#!/usr/bin/env bash
# The ROS 2 backend against an independent DDS (Cyclone DDS via PyPI cyclonedds) in a private network
# namespace: no DDS traffic leaves the machine. Four runs:
#  1. the link: good and malformed messages on every input, a QoS mismatch, every output received;
#     and ROS 2's own graph (rclpy, rmw_fastrtps) lists the node in its enclave with its topics;
#  2. co_carry to success over DDS, the peer running the simulator's physics in lock-step
#     (sim_peer.py + the sim_bridge example), its FT, odometry and motion capture stamped by their
#     own clocks (+0.5, -2, +0.3 ms), its summary the simulator's (summary_match.py), and its
#     recording read back by the MCAP readers; meanwhile tree_peer.py decodes the tree's status
#     changes, its latched description and /diagnostics, and checks them against the run's summary;
#  3. the same task with the peer going silent at 20 s (the watchdog must stop the base within
#     0.5 s, /diagnostics names the silence), then Ctrl-C (the robot left commanded to stop, its torque ramped to zero within the
#     rate limit as the peer receives it, the recording closed);
#  4. a seeded bug over DDS (tests/verify_mutants/unclamp_before_release.ron): the run-time monitor
#     reports the properties the simulator's reports, `on_violation: hold` holds the robot (the
#     task fails), and the bag holds each violation on /mocaman/properties (read by rosbags).
# Usage: interop.sh TARGET_DIR PYTHON OUT_DIR  (TARGET_DIR holds mocaman and examples/)
set -euo pipefail
bin=$(cd "$1" && pwd); python="$2"; out="$3"; here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mkdir -p "$out"
run() {
  set -euo pipefail
  ip link set lo up multicast on
  cd "$root"
  echo "--- 1. the link (link_check against robot_peer.py), and ROS 2's own view of the node (rclpy)"
  "$python" "$here/robot_peer.py" --seconds 7 & peer=$!
  "$bin/examples/link_check" --seconds 6 --config "$here/link.ron" & link=$!
  rc=0
  "$python" "$here/ros2_graph.py" --seconds 5 || rc=1
  wait "$link" || rc=1
  wait "$peer" || rc=1
  [ $rc = 0 ] || { echo "FAILED: the link"; exit 1; }

  echo "--- 2. co_carry over DDS, the simulator's physics in the peer, each driver on its own clock"
  # The FT stamps 0.5 ms ahead of the joint states (the cycle's time), odometry 2 ms behind, motion
  # capture 0.3 ms ahead: within the 1 ms skew every sample is fresh.
  "$python" "$here/tree_peer.py" --watch "$out/tree_peer.json" --seconds 300 & tree_peer=$!
  # The run starts once the watcher's readers exist (it would miss the tree's first status).
  for _ in $(seq 300); do [ -e "$out/tree_peer.json.ready" ] && break; sleep 0.1; done
  [ -e "$out/tree_peer.json.ready" ] || { echo "FAILED: tree_peer.py did not start"; exit 1; }
  "$python" "$here/sim_peer.py" --bridge "$bin/examples/sim_bridge" \
    --scenario tasks/co_carry.scenario.ron --codes \
    --ft-offset-us 500 --odom-offset-us -2000 --pose-offset-us 300 & peer=$!
  "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config "$here/carry.ron" --out "$out/carry_bag" \
    > "$out/carry.txt" 2>&1 || rc=1
  wait "$peer" || rc=1
  wait "$tree_peer" || rc=1
  cat "$out/carry.txt"
  [ $rc = 0 ] || { echo "FAILED: co_carry over DDS"; exit 1; }
  # The tree's statuses and the backend's health on the wire, against the run's summary.
  "$python" "$here/tree_peer.py" --check "$out/tree_peer.json" "$out/carry.txt" \
    || { echo "FAILED: the tree and /diagnostics on the wire"; exit 1; }
  # The summary tells the simulator's story of the same task and scenario (phases, gestures,
  # clamp and supervisor events).
  "$bin/mocaman" run tasks/co_carry.ron --out "$out/sim_bag" > "$out/sim.txt"
  "$python" "$here/summary_match.py" "$out/sim.txt" "$out/carry.txt"
  "$python" "$root/tests/recording/read_bag.py" "$out/carry_bag" --expect-success --robot
  "$python" "$root/tests/recording/read_mcap.py" "$out/carry_bag"

  echo "--- 3. the peer goes silent at 20 s, then Ctrl-C"
  "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config "$here/carry.ron" --out "$out/stall_bag" \
    > "$out/stall.txt" 2>&1 & m=$!
  "$python" "$here/tree_peer.py" --watch "$out/stall_peer.json" --seconds 300 --until-pid $m & tree_peer=$!
  "$python" "$here/sim_peer.py" --bridge "$bin/examples/sim_bridge" \
    --scenario tasks/co_carry.scenario.ron --codes --stall-at 20 --interrupt $m || rc=1
  wait "$m" && { echo "FAILED: an interrupted run must not exit 0"; rc=1; }
  cat "$out/stall.txt"
  grep -q "interrupted: Ctrl-C" "$out/stall.txt" || { echo "FAILED: no interruption reported"; rc=1; }
  grep -qE "watchdog stops: [1-9]" "$out/stall.txt" || { echo "FAILED: the watchdog did not stop the base"; rc=1; }
  wait "$tree_peer" || rc=1
  # The silence shows on /diagnostics: the control loop's status turns ERROR.
  "$python" "$here/tree_peer.py" --check-silence "$out/stall_peer.json" || rc=1
  "$python" "$root/tests/recording/read_mcap.py" "$out/stall_bag" || rc=1
  [ $rc = 0 ] || { echo "FAILED: silence and Ctrl-C"; exit 1; }

  echo "--- 4. a seeded bug over DDS: the worker asked to unclamp with the case in the hand"
  bug=tests/verify_mutants/unclamp_before_release.ron
  "$python" "$here/sim_peer.py" --bridge "$bin/examples/sim_bridge" \
    --scenario tasks/co_carry.scenario.ron --codes --expect-failure & peer=$!
  "$bin/mocaman" run "$bug" --backend ros2 --config "$here/carry.ron" --out "$out/bug_bag" \
    > "$out/bug.txt" 2>&1 && { echo "FAILED: a run that violated a property must not exit 0"; rc=1; }
  wait "$peer" || rc=1
  cat "$out/bug.txt"
  # The same properties as in the simulator (tests/properties.rs, the_monitor_catches_the_seeded_bugs_in_the_simulator).
  for p in no_unclamp_while_holding released_before_unclamp; do
    grep -q "^  $p first at" "$out/bug.txt" || { echo "FAILED: $p not reported"; rc=1; }
  done
  [ "$(grep -c ' first at ' "$out/bug.txt")" = 2 ] || { echo "FAILED: other properties reported"; rc=1; }
  grep -q "^  released_before_unclamp first at .*; the robot was held)" "$out/bug.txt" || { echo "FAILED: no hold reported"; rc=1; }
  grep -q '^task `co_carry`: FAILURE' "$out/bug.txt" || { echo "FAILED: the held task did not fail"; rc=1; }
  "$python" "$root/tests/recording/read_bag.py" "$out/bug_bag" --robot \
    --expect-property no_unclamp_while_holding --expect-property released_before_unclamp || rc=1
  [ $rc = 0 ] || { echo "FAILED: the seeded bug over DDS"; exit 1; }
  echo "ros2 interop: the link, co_carry over DDS (the tree and /diagnostics on the wire), the watchdog and Ctrl-C, a seeded bug's properties over DDS and in its bag: all passed"
}
export -f run
export bin python here root out
exec unshare -n bash -c run
