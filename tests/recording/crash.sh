#!/usr/bin/env bash
# A run killed with SIGKILL leaves a bag that reads up to its last closed file. Waits (on the file,
# not on time) until metadata.yaml lists a closed MCAP file, kills the run, and reads the bag with
# rosbags. Usage: crash.sh MOCAMAN PYTHON OUT_DIR
set -euo pipefail
mocaman=$1; python=$2; out=$3
rm -rf "$out"
"$mocaman" run tasks/co_carry.ron --out "$out" > /dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  if grep -q "^    - path:" "$out/metadata.yaml" 2>/dev/null; then break; fi
  if ! kill -0 "$pid" 2>/dev/null; then echo "the run ended before a file closed"; exit 1; fi
  sleep 0.05
done
kill -9 "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
"$python" tests/recording/read_bag.py "$out"
