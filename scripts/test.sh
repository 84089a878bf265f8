#!/usr/bin/env bash
# Run every test of the project: style, lints, the Rust test suites, and the cross-checks against
# independent implementations (their Python venv is made by scripts/venv.sh). The README's test command.
# The last line counts tests (Rust tests + cross-checked models + the py_trees cross-check) as "summary: N passed, M failed".
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT
stages_failed=()
stage() { # name, command...
  local name=$1; shift
  echo "==> $name"
  if ! "$@" 2>&1 | tee "$log/$name.txt"; then stages_failed+=("$name"); echo "FAILED: $name"; fi
}
stage rustfmt cargo fmt --all --check
stage clippy cargo clippy --workspace --all-targets --quiet -- -D warnings
stage rust-tests cargo nextest run --workspace --no-fail-fast
python=$(bash scripts/venv.sh) || { echo "FAILED: venv"; exit 1; }
stage build cargo build --quiet --bin mocaman
stage pinocchio "$python" tests/pinocchio/crosscheck.py --mocaman target/debug/mocaman --states 100
stage pytrees "$python" tests/semantics/pytrees_crosscheck.py target/debug/mocaman --random 300
# The BehaviorTree.CPP export run in BT.CPP 4.8.2 itself (built from source into target/btcpp, ~3 min the first time).
stage btcpp bash -c "oracle=\$(bash tests/btcpp/build.sh) && '$python' tests/btcpp/crosscheck.py target/debug/mocaman \"\$oracle\" --random 300"
stage tasks cargo run --quiet -- check tasks/co_carry.ron tasks/co_drill.ron tasks/co_carry_recover.ron
stage verify cargo run --quiet -- verify --deny-warnings tasks/
# The third check of the tasks' properties: perturbed scenarios in the simulator (docs/verify.md §Properties).
stage simulate bash -c "cargo run --quiet -- verify --deny-warnings --simulate 8 tasks/co_carry.ron tasks/co_drill.ron && cargo run --quiet -- verify --deny-warnings --simulate 8 --scenario tasks/co_carry.scenario.ron tasks/co_carry_recover.ron"
bag="$log/co_carry_bag"
stage recording bash -c "cargo run --quiet -- run tasks/co_carry.ron --out '$bag' > '$log/co_carry_summary.txt' && cat '$log/co_carry_summary.txt' && '$python' tests/recording/read_bag.py '$bag' --expect-success && '$python' tests/recording/read_mcap.py '$bag' && '$python' tests/recording/carry_metrics.py '$bag' --check-summary '$log/co_carry_summary.txt'"
stage ros2 bash -c "cargo build --quiet --bin mocaman -p mocaman -p mocaman-ros2 --examples && bash tests/ros2/interop.sh target/debug '$python' '$log/ros2'"
stage ros2-fastdds bash -c "peer=\$(bash scripts/fastdds.sh) && cargo build --quiet --bin mocaman -p mocaman -p mocaman-ros2 --examples && CARGO_TARGET_DIR=target/rustdds-vendored cargo test --quiet --manifest-path engine/ros2/vendor/rustdds/Cargo.toml --lib --no-run && bash tests/ros2/interop_fastdds.sh target/debug \"\$peer\" '$log/ros2-fastdds'"
# co_carry and co_drill on MuJoCo (a physics engine we did not write) over Cyclone DDS (tests/mujoco/).
stage mujoco bash tests/mujoco/run.sh target/debug/mocaman "$python" "$log/mujoco"
stage crash bash tests/recording/crash.sh target/debug/mocaman "$python" "$log/killed_bag"

# Count tests: nextest's summary line, and one per cross-checked model.
rust_passed=$(grep -oE '[0-9]+ tests? run: [0-9]+ passed' "$log/rust-tests.txt" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
rust_run=$(grep -oE '[0-9]+ tests? run' "$log/rust-tests.txt" | grep -oE '^[0-9]+' || echo 0)
models_ok=$(grep -cE '^[^ ].*: nv=[0-9]+, .*: ok$' "$log/pinocchio.txt" || true)
models_bad=$(grep -cE '^[^ ].*: nv=[0-9]+, .*FAILED' "$log/pinocchio.txt" || true)
trees_line=$(grep -E '^py_trees [0-9.]+: [0-9]+ scenarios' "$log/pytrees.txt" || true)
trees_run=$(echo "$trees_line" | grep -oE ': [0-9]+ scenarios' | grep -oE '[0-9]+' || echo 0)
trees_bad=$(echo "$trees_line" | grep -oE '[0-9]+ differ' | grep -oE '[0-9]+' || echo 0)
trees_run=${trees_run:-0}; trees_bad=${trees_bad:-0}
# The py_trees cross-check counts as one test (its scenarios are reported on the line below).
trees_ok=$(( trees_run > 0 && trees_bad == 0 ? 1 : 0 ))
# So does the BehaviorTree.CPP cross-check.
btcpp_line=$(grep -E '^BehaviorTree.CPP [0-9.]+: [0-9]+ trees compared' "$log/btcpp.txt" || true)
btcpp_run=$(echo "$btcpp_line" | grep -oE ': [0-9]+ trees' | grep -oE '[0-9]+' || echo 0)
btcpp_bad=$(echo "$btcpp_line" | grep -oE '[0-9]+ differ' | grep -oE '[0-9]+' || echo 0)
btcpp_run=${btcpp_run:-0}; btcpp_bad=${btcpp_bad:-0}
btcpp_ok=$(( btcpp_run > 0 && btcpp_bad == 0 ? 1 : 0 ))
passed=$((rust_passed + models_ok + trees_ok + btcpp_ok))
failed=$((rust_run - rust_passed + models_bad + (1 - trees_ok) + (1 - btcpp_ok) + ${#stages_failed[@]}))
echo "rust tests: $rust_passed of $rust_run passed; pinocchio models: $models_ok agree, $models_bad disagree; py_trees scenarios: $((trees_run - trees_bad)) of $trees_run agree; BT.CPP trees: $((btcpp_run - btcpp_bad)) of $btcpp_run agree; failed stages: ${stages_failed[*]:-none}"
echo "summary: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
