#!/usr/bin/env bash
# Run every test of the project: style, lints, the Rust test suites, and the cross-checks against
# independent implementations (their Python venv is made by scripts/venv.sh). The README's test command.
# The last line counts tests (Rust tests + cross-checked models) as "summary: N passed, M failed".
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

# Count tests: nextest's summary line, and one per cross-checked model.
rust_passed=$(grep -oE '[0-9]+ tests? run: [0-9]+ passed' "$log/rust-tests.txt" | grep -oE '[0-9]+ passed' | grep -oE '[0-9]+' || echo 0)
rust_run=$(grep -oE '[0-9]+ tests? run' "$log/rust-tests.txt" | grep -oE '^[0-9]+' || echo 0)
models_ok=$(grep -cE '^[^ ].*: nv=[0-9]+, .*: ok$' "$log/pinocchio.txt" || true)
models_bad=$(grep -cE '^[^ ].*: nv=[0-9]+, .*FAILED' "$log/pinocchio.txt" || true)
passed=$((rust_passed + models_ok))
failed=$((rust_run - rust_passed + models_bad + ${#stages_failed[@]}))
echo "rust tests: $rust_passed of $rust_run passed; pinocchio models: $models_ok agree, $models_bad disagree; failed stages: ${stages_failed[*]:-none}"
echo "summary: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
