#!/usr/bin/env bash
# Fuzz every reader of untrusted input for a bounded time: the RON reader, task files, scenarios,
# URDF and inspect's state files (fuzz/fuzz_targets/). Usage: bash scripts/fuzz.sh [SECONDS]
# (per target, default 60). Installs cargo-fuzz from crates.io if it is missing. The corpora start
# from the shipped files (target/fuzz-corpus/, not committed); a crash is left in
# fuzz/artifacts/TARGET/ and must become a test: copy it to fuzz/regressions/TARGET/, which
# tests/fuzz_regressions.rs replays through the same code on every test run.
# Prints one line per target: `fuzz TARGET: N executions in S s, C corpus entries, crashes: K`.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
seconds=${1:-60}
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked --version 0.13.2 >&2
# cargo-fuzz's instrumentation flags are nightly-only options: allow them on the stable
# toolchain, which is the machine's only one. No sanitizer: the code has no `unsafe` (the
# workspace denies it), so ASan would find nothing Rust's own checks do not.
export RUSTC_BOOTSTRAP=1
corpus=$root/target/fuzz-corpus
seed() { # target, files...
  local t=$1; shift
  mkdir -p "$corpus/$t"
  for f in "$@"; do [ -f "$f" ] && cp "$f" "$corpus/$t/seed-$(basename "$f")"; done
}
seed ron_reader tasks/*.ron tasks/subtrees/*.ron tasks/scripts/*.ron tests/fixtures/tasks/*.ron robots/moca/*.ron
seed task tasks/co_carry.ron tasks/co_drill.ron tasks/co_carry_recover.ron tasks/subtrees/*.ron tests/fixtures/tasks/*.ron
seed scenario tasks/*.scenario.ron
seed urdf robots/moca/moca.urdf tests/fixtures/urdf/*.urdf
seed state tests/fixtures/state/*.json
targets=(ron_reader task scenario urdf state)
failed=0
(cd fuzz && cargo fuzz build --sanitizer none --release >&2) || exit 1
for t in "${targets[@]}"; do
  log=$(mktemp)
  start=$(date +%s.%N)
  (cd fuzz && cargo fuzz run --sanitizer none --release "$t" "$corpus/$t" -- \
      -max_total_time="$seconds" -print_final_stats=1 -max_len=65536 -timeout=10 -rss_limit_mb=2048) >"$log" 2>&1
  rc=$?
  end=$(date +%s.%N)
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo 0)
  entries=$(ls "$corpus/$t" | wc -l)
  crashes=$(ls "fuzz/artifacts/$t" 2>/dev/null | wc -l)
  printf 'fuzz %s: %s executions in %.0f s, %s corpus entries, crashes: %s\n' "$t" "${execs:-0}" "$(echo "$end - $start" | bc)" "$entries" "$crashes"
  if [ $rc -ne 0 ]; then failed=1; tail -n 30 "$log"; fi
  rm -f "$log"
done
exit $failed
