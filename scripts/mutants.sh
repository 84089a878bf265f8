#!/usr/bin/env bash
# Mutation testing of one crate with cargo-mutants (crates.io): every mutant of the crate's source
# is built and the crate's own tests are run against it; a mutant no test notices is "missed".
# Usage: bash scripts/mutants.sh [CRATE] [EXTRA cargo-mutants ARGS...]   (default mocaman-safety)
# Installs cargo-mutants if it is missing. Runs --in-place (no copy of the tree; the worktree's own
# target/ is reused), so cargo-mutants edits the crate's files while it runs and restores each one
# after its mutant. For that reason the script refuses to start when the crate's directory has
# uncommitted changes, and on exit (even after Ctrl-C) restores the directory to HEAD if a mutant
# was left behind, and says so. Output: target/mutants/CRATE/mutants.out/ (caught.txt, missed.txt,
# unviable.txt, timeout.txt, outcomes.json). Last line printed:
#   mutants CRATE: N mutants, C caught, M missed, U unviable, T timeouts; caught C of V viable (P %)
# where viable = caught + missed + timeouts (a timeout counts as not caught).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
crate=${1:-mocaman-safety}
shift || true
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked >&2 || exit 1
pkgid=$(cargo pkgid -p "$crate") || { echo "mutants: no crate \`$crate\` in the workspace" >&2; exit 2; }
dir=${pkgid#path+file://}
dir=${dir%%#*}
rel=${dir#"$root"/}
if [ -n "$(git status --porcelain -- "$rel")" ]; then
  echo "mutants: $rel has uncommitted changes; commit or stash them first (the run edits it in place)" >&2
  git status --short -- "$rel" >&2
  exit 2
fi
restore() {
  if [ -n "$(git status --porcelain --untracked-files=no -- "$rel")" ]; then
    # An interrupted run leaves a mutant behind; a proptest failing under a mutant writes its
    # seed to a *.proptest-regressions file. Neither belongs to the tree.
    echo "mutants: the run left these files of $rel changed; restoring them to HEAD:" >&2
    git status --short --untracked-files=no -- "$rel" >&2
    git checkout -- "$rel"
  fi
}
trap restore EXIT
trap 'exit 130' INT TERM
out=$root/target/mutants/$crate
mkdir -p "$out"
start=$(date +%s)
cargo mutants --in-place --package "$crate" --test-tool nextest --output "$out" "$@"
rc=$?
end=$(date +%s)
count() { # lines of one outcome list (absent when cargo-mutants stopped early)
  if [ -f "$out/mutants.out/$1.txt" ]; then grep -c . "$out/mutants.out/$1.txt" || true; else echo 0; fi
}
caught=$(count caught)
missed=$(count missed)
unviable=$(count unviable)
timeouts=$(count timeout)
viable=$((caught + missed + timeouts))
total=$((viable + unviable))
pct=$(awk -v c="$caught" -v v="$viable" 'BEGIN { if (v > 0) printf "%.1f", 100 * c / v; else print "n/a" }')
if [ "$missed" -gt 0 ]; then
  echo "missed mutants:"
  sed 's/^/  /' "$out/mutants.out/missed.txt"
fi
echo "mutants $crate: $total mutants, $caught caught, $missed missed, $unviable unviable, $timeouts timeouts; caught $caught of $viable viable ($pct %) in $((end - start)) s"
# cargo-mutants exits 2 when a mutant is missed, 3 on a timeout; keep its status.
exit "$rc"
