#!/bin/sh
# Runs crates/proficio-lab/peer/cp_sat_peer.py (OR-Tools CP-SAT on a proficio problem file) with an interpreter
# that has ortools. The first run creates a virtual environment in target/cp-sat-venv and
# installs ortools from PyPI into it; later runs reuse it. Arguments go to the script, e.g.
#
#   scripts/cp-sat-peer.sh problem.json --schedule s.json --status status.json --time-limit 10
#
# `--setup` only creates the environment and prints its interpreter's path.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
venv="$root/target/cp-sat-venv"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import ortools" 2>/dev/null; then
    echo "cp-sat-peer: installing ortools into $venv" >&2
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet 'ortools>=9.15,<9.16' >&2
fi
if [ "${1:-}" = "--setup" ]; then
    echo "$venv/bin/python"
    exit 0
fi
exec "$venv/bin/python" "$root/crates/proficio-lab/peer/cp_sat_peer.py" "$@"
