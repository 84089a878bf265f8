#!/usr/bin/env bash
# The lock-step run's speed (BENCHMARKS.md, "MuJoCo plant"): co_carry on MuJoCo (peer.py) and, side
# by side in the same namespace, in interleaved rounds, co_carry with the built-in simulator's
# physics behind the same kind of DDS peer (tests/ros2/sim_peer.py + examples/sim_bridge), both
# against `mocaman run --backend ros2` (trigger JointStates). Each prints simulated and wall time.
# Then the plant alone, without DDS or controller (plant steps per second).
# Usage: bench.sh TARGET_DIR PYTHON [ROUNDS]   (TARGET_DIR holds mocaman and examples/sim_bridge)
set -euo pipefail
bin=$(cd "$1" && pwd); python="$2"; rounds="${3:-2}"
here=$(cd "$(dirname "$0")" && pwd); root=$(cd "$here/../.." && pwd)
run() {
  set -euo pipefail
  ip link set lo up multicast on
  cd "$root"
  out=$(mktemp -d)
  for r in $(seq "$rounds"); do
    echo "--- round $r: the built-in simulator's physics in the peer"
    "$python" "$root/tests/ros2/sim_peer.py" --bridge "$bin/examples/sim_bridge" \
      --scenario tasks/co_carry.scenario.ron --codes & peer=$!
    "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config tests/ros2/carry.ron --out "$out/sim$r" > "$out/sim$r.txt" 2>&1
    wait $peer
    grep -E "cycle time" "$out/sim$r.txt"
    echo "--- round $r: MuJoCo in the peer"
    "$python" "$here/peer.py" --scenario tasks/co_carry.scenario.ron --codes & peer=$!
    "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config tests/ros2/carry.ron --out "$out/mj$r" > "$out/mj$r.txt" 2>&1
    wait $peer
    grep -E "cycle time" "$out/mj$r.txt"
  done
  rm -rf "$out"
  echo "--- the plant alone (no DDS, no controller): 5000 steps holding still"
  "$python" - <<'EOF'
import os, sys, time
sys.path.insert(0, os.path.join(os.getcwd(), "tests/mujoco"))
import numpy as np
from plant import Plant
from scenario import load_scenario
p = Plant(load_scenario("tasks/co_carry.scenario.ron"))
t = time.perf_counter()
for _ in range(5000):
    p.sense()
    p.step(np.zeros(7), np.zeros(3), 0.0)
dt = time.perf_counter() - t
print(f"plant alone: 5000 steps in {dt:.2f} s: {dt / 5000 * 1e6:.0f} us per step, {5.0 / dt:.1f}x real time")
EOF
}
export -f run
export bin python here root rounds
exec unshare -n bash -c run
