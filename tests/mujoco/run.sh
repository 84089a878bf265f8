#!/usr/bin/env bash
# The paper's tasks on a physics engine the project did not write: MuJoCo (tests/mujoco/plant.py)
# plays MOCA, the worker and the objects behind the drivers' topics (peer.py, Cyclone DDS), and
# `mocaman run TASK --backend ros2` drives it in lock-step (tests/ros2/carry.ron: one control cycle
# per joint state). Both run inside a private network namespace, as tests/ros2/interop.sh does.
# For each task: the peer's checks (success on the status topic, the clamp held, nothing held at
# the end, no Panda reflex), the recording read back by rosbags and Foxglove's MCAP readers, then
# analyze.py: the carry-quality figures and the plots.
#
# Usage: run.sh BIN PYTHON OUT_DIR [TASK...] [-- PEER_ARGS...]
#   BIN: the mocaman binary; TASK: co_carry, co_drill (default both); PEER_ARGS go to peer.py
#   (e.g. `--set base_lag_s=0.3`).
set -euo pipefail
bin=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); python="$2"; out="$3"; shift 3
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
tasks=(); peer_args=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--" ]; then shift; peer_args=("$@"); break; fi
  tasks+=("$1"); shift
done
[ ${#tasks[@]} -gt 0 ] || tasks=(co_carry co_drill)
mkdir -p "$out"
run() {
  set -euo pipefail
  ip link set lo up multicast on
  cd "$root"
  rc=0
  "$python" "$here/plant_checks.py" "$bin" || { echo "FAILED: the plant's own checks"; exit 1; }
  for task in "${tasks[@]}"; do
    echo "--- $task on MuJoCo over DDS"
    rm -rf "$out/$task"; mkdir -p "$out/$task"
    "$python" "$here/peer.py" --scenario "tasks/$task.scenario.ron" --codes --out "$out/$task" "${peer_args[@]}" & peer=$!
    "$bin" run "tasks/$task.ron" --backend ros2 --config tests/ros2/carry.ron --out "$out/$task/bag" \
      > "$out/$task/mocaman.txt" 2>&1 & m=$!
    wait "$peer" || rc=1
    # Under the JointStates trigger the backend's clock stops with the peer: a peer that ended
    # early (a failed check) leaves it waiting; after 10 s it gets Ctrl-C.
    for _ in $(seq 100); do kill -0 "$m" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$m" 2>/dev/null; then echo "the peer has ended; mocaman still runs: Ctrl-C"; kill -INT "$m"; fi
    wait "$m" || rc=1
    grep -E "^task |supervisor|conjoined|clamp" "$out/$task/mocaman.txt" | head -20 || true
    if [ -d "$out/$task/bag" ]; then
      "$python" "$root/tests/recording/read_bag.py" "$out/$task/bag" --expect-success --robot || rc=1
      "$python" "$root/tests/recording/read_mcap.py" "$out/$task/bag" || rc=1
      "$python" "$here/analyze.py" "$out/$task" --plots || rc=1
    else
      echo "FAILED: $task: no recording"; rc=1
    fi
    [ $rc = 0 ] || { echo "FAILED: $task on MuJoCo (the backend's output: $out/$task/mocaman.txt)"; tail -30 "$out/$task/mocaman.txt"; exit 1; }
  done
  echo "mujoco: ${tasks[*]} on MuJoCo over DDS: all passed"
}
export -f run
export bin python here root out
export tasks_list="${tasks[*]}" peer_list="${peer_args[*]:-}"
exec unshare -n bash -c 'tasks=($tasks_list); peer_args=($peer_list); run'
