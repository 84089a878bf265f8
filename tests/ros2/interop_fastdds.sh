#!/usr/bin/env bash
# The ROS 2 backend against eProsima Fast DDS (Debian's libfastrtps 2.9, ROS 2's default
# middleware), a C++ peer built by scripts/fastdds.sh, in a private network namespace: no DDS
# traffic leaves the machine. The matrix (after the vendored RustDDS's unit tests):
#  1. the link: good and malformed messages (NaN among them) on every input, a best-effort
#     clamp-switch writer against our reliable subscription (a QoS mismatch), every output decoded
#     bit for bit by Fast CDR;
#  2. drivers started first, each on its own clock, the FT stamped -2, 0 and +0.5 ms off the
#     joint states, under both triggers: the first torque and hand commands mocaman writes reach
#     the drivers, the supervisor is ready and never faults, the stamps are taken, the node
#     announces its enclave; in lock-step (every stream on one driver clock, trigger JointStates)
#     at -2, 0, +0.5, +0.9 ms with the robot's own watchdogs: no fault (the stalls of 7-20 ms
#     of a loaded machine absorbed; only one of 0.4 s or more excuses one); then the
#     controllers' subscriptions coming up after the data: the first commands still reach them;
#  3. two writers on the FT topic: reported, refused, and the supervisor stops the robot;
#  4. NaN wrenches: refused, the base stopped (zero twist), the supervisor faulted;
#  5. a misbehaving driver (10 kHz, a JointState with 10^5 joints, a 1 MB frame id): load_check.
# Usage: interop_fastdds.sh TARGET_DIR PEER OUT_DIR  (TARGET_DIR holds mocaman and examples/)
set -euo pipefail
bin=$(cd "$1" && pwd); peer="$2"; out="$3"; here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
mkdir -p "$out"
run() {
  set -euo pipefail
  ip link set lo up multicast on
  cd "$root"
  fail() { echo "FAILED: $*"; exit 1; }
  echo "--- 0. the vendored RustDDS's unit tests (its fixes among them: engine/ros2/vendor/rustdds/PATCHES.md)"
  # All but one: udpl_multicast_address joins a group on the machine's default multicast route,
  # which a private namespace with only `lo` has not ("No such device").
  if ! CARGO_TARGET_DIR="$root/target/rustdds-vendored" cargo test --quiet --offline \
      --manifest-path "$root/engine/ros2/vendor/rustdds/Cargo.toml" --lib -- \
      --skip network::udp_listener::tests::udpl_multicast_address > "$out/rustdds_tests.txt" 2>&1; then
    tail -40 "$out/rustdds_tests.txt"
    fail "RustDDS's unit tests"
  fi
  grep -E "^test result" "$out/rustdds_tests.txt"
  echo "--- 1. the link (link_check against the Fast DDS peer)"
  "$peer" link --seconds 7 & p=$!
  rc=0
  "$bin/examples/link_check" --seconds 6 --config "$here/link.ron" || rc=1
  wait "$p" || rc=1
  [ $rc = 0 ] || fail "the link against Fast DDS"

  # mocaman against drivers that started first; $1 config, $2.. the peer's options.
  drivers() {
    local cfg=$1 name=$2; shift 2
    "$peer" drivers --seconds 30 --until-file "$out/$name.done" "$@" > "$out/$name.peer.txt" 2>&1 & p=$!
    sleep 1.5
    "$bin/mocaman" run tasks/co_carry.ron --backend ros2 --config "$here/fastdds/$cfg.ron" \
      --duration-s "${DURATION:-1.5}" --out "$out/$name.bag" > "$out/$name.txt" 2>&1 || true
    touch "$out/$name.done"
    local prc=0
    wait "$p" || prc=1
    cat "$out/$name.txt" "$out/$name.peer.txt"
    return $prc
  }
  # No fault in run $1, unless the machine stalled for 0.4 s or more (a silence between cycles
  # that long faults any run: the 0.5 s watchdogs of timer.ron and joint_states.ron, and in
  # lock-step a burst of the data held up meanwhile). A wrong clock policy faults, or never gets
  # ready (checked apart), without any stall.
  no_fault() {
    if grep -qE "^supervisor:.*Fault" "$out/$1.txt"; then
      gap=$(grep -oE "longest silence between cycles [0-9]+" "$out/$1.txt" | grep -oE "[0-9]+$" || echo 0)
      [ "$gap" -ge 400 ] || fail "$1: the supervisor faulted"
      echo "note: $1: a stall of $gap ms faulted the run; not a clock-policy failure"
    fi
  }
  echo "--- 2. drivers first, independent clocks: FT offsets -2, 0, +0.5 ms, both triggers"
  for cfg in timer joint_states; do
    for off in -2000 0 500; do
      name="$cfg.$off"
      echo "-- trigger $cfg, FT clock $off us"
      drivers "$cfg" "$name" --ft-offset-us "$off" --expect-first-command --expect-enclave / || fail "$name: the drivers' checks"
      grep -q "supervisor: 0.00 s Ready" "$out/$name.txt" || fail "$name: the supervisor was not ready at the start"
      no_fault "$name"
      grep -q "start-up: every command topic had a subscriber" "$out/$name.txt" || fail "$name: no start-up report"
      # The FT runs at the joint states' rate: a clock policy that refused its stamps would take
      # few of them (and the supervisor would fault). Counted against the joint states of the
      # same run, so that a stall of the machine, which drops both alike, does not matter; the
      # FT samples refused as ahead of a late joint state (under JointStates) are printed.
      acc=$(grep -oE "^  wrench: [0-9]+ accepted" "$out/$name.txt" | grep -oE "[0-9]+" || echo 0)
      js=$(grep -oE "^  joint_states: [0-9]+ accepted" "$out/$name.txt" | grep -oE "[0-9]+" || echo 0)
      fut=$(grep -E "^  wrench:" "$out/$name.txt" | grep -oE "FromTheFuture [0-9]+" | grep -oE "[0-9]+" || echo 0)
      echo "$name: wrench $acc accepted ($fut ahead of the cycle's clock), joint states $js accepted"
      [ "$js" -gt 0 ] && [ $((acc * 2)) -ge "$js" ] || fail "$name: wrench $acc accepted against $js joint states ($fut from the future)"
    done
  done

  echo "--- 2b. one driver clock for every stream (lock-step), the FT -2, 0, +0.5, +0.9 ms, the robot's watchdogs"
  # Trigger JointStates: the cycle's time is the joint states' stamp, so with every stream on
  # the driver's clock a stall of the machine delays the cycles without ageing a sample, and the
  # default watchdogs (5 ms joints, 10 ms FT) stay: a fault is the clock policy's, unless the
  # machine stalled 0.4 s or more (no_fault).
  for off in -2000 0 500 900; do
    name="lockstep.$off"
    echo "-- lock-step, FT $off us"
    drivers lockstep "$name" --lockstep --ft-offset-us "$off" --expect-first-command --expect-enclave / || fail "$name: the drivers' checks"
    grep -q "supervisor: 0.00 s Ready" "$out/$name.txt" || fail "$name: the supervisor was not ready at the start"
    no_fault "$name"
    acc=$(grep -oE "^  wrench: [0-9]+ accepted" "$out/$name.txt" | grep -oE "[0-9]+" || echo 0)
    js=$(grep -oE "^  joint_states: [0-9]+ accepted" "$out/$name.txt" | grep -oE "[0-9]+" || echo 0)
    echo "$name: wrench $acc accepted, joint states $js accepted"
    [ "$js" -gt 0 ] && [ $((acc * 2)) -ge "$js" ] || fail "$name: wrench $acc accepted against $js joint states"
  done

  echo "--- 2c. the controllers' subscriptions come up after the data (0.5 s after mocaman started)"
  # As ros2_control's spawner loads the effort controller after the joint state broadcaster:
  # fresh data at once, no subscriber yet. Whatever mocaman would publish before the match is
  # lost to a volatile subscriber, so the first command must wait for it.
  drivers timer late_controllers --commands-after-s 2.0 --expect-first-command || fail "late controllers: the drivers' checks"
  grep -q "supervisor: 0.00 s Ready" "$out/late_controllers.txt" || fail "late controllers: the supervisor was not ready at the start"

  echo "--- 3. two writers on the FT topic"
  drivers timer two_writers --two-writers || true
  grep -q "^two writers: /ft_sensor/wrench" "$out/two_writers.txt" || fail "two writers not reported"
  grep -qE "^supervisor:.*Fault\(FtStale\)" "$out/two_writers.txt" || fail "two writers did not stop the robot"
  grep -qE "^  wrench:.*SecondWriter [1-9]" "$out/two_writers.txt" || fail "no sample refused as SecondWriter"

  echo "--- 4. a NaN wrench"
  DURATION=4.5 drivers timer nan --nan-at-s 4.0 || fail "the NaN wrench did not stop the base"
  # The link refuses every NaN sample (NonFinite), so the stream ages: FtStale.
  grep -qE "^supervisor:.*Fault\(Ft(Stale|NonFinite)\)" "$out/nan.txt" || fail "no FT fault"
  grep -qE "^  wrench:.*NonFinite [1-9]" "$out/nan.txt" || fail "no NaN wrench refused"

  echo "--- 5. a misbehaving driver"
  "$peer" load --seconds 6 & p=$!
  rc=0
  "$bin/examples/load_check" --seconds 5 || rc=1
  wait "$p" || rc=1
  [ $rc = 0 ] || fail "the misbehaving driver"
  echo "ros2 interop (Fast DDS): the link, drivers first on their own clocks under both triggers, two writers, NaN, load: all passed"
}
export -f run
export bin peer here root out
exec unshare -n bash -c run
