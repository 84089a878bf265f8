#!/usr/bin/env bash
# Make (or reuse) the project's Python venv with the peers of scripts/requirements-peers.txt.
# Prints the venv's python. Idempotent: reinstalls only when the requirements change.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv="${MOCAMAN_VENV:-$root/.venv}"
req="$root/scripts/requirements-peers.txt"
stamp="$venv/.requirements.sha256"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  python3 -m venv "$venv" >&2
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
  echo "$want" > "$stamp"
fi
echo "$venv/bin/python"
