#!/usr/bin/env bash
# Run every test of the project: style, lints, the Rust test suites, and the cross-checks against
# independent implementations (their Python venv is made by scripts/venv.sh). The README's test command.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
passed=0
failed=0
stage() { # name, command...
  local name=$1; shift
  echo "==> $name"
  if "$@"; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAILED: $name"; fi
}
stage "rustfmt" cargo fmt --all --check
stage "clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
stage "rust tests" cargo nextest run --workspace --no-fail-fast
python=$(bash scripts/venv.sh)
stage "build mocaman" cargo build --quiet --bin mocaman
stage "pinocchio cross-check" "$python" tests/pinocchio/crosscheck.py --mocaman target/debug/mocaman --states 100
echo "test stages: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
