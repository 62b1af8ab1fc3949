#!/usr/bin/env bash
# The README's RLlib recipe, in a virtual environment of its own: ray[rllib] pins
# gymnasium==1.2.2, which the main environment (gymnasium 1.4) does not take.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
venv="${RLLIB_VENV:-$repo/.venv-rllib}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip 2>&1 | grep -v "^WARNING: Location" || true
fi
"$venv/bin/pip" install -q torch==2.13.0 "ray[rllib]==2.60.*" pytest -e "$repo" 2>&1 \
  | grep -v "^WARNING: Location" || true
cd "$repo"
"$venv/bin/python" -m pytest -q -p no:cacheprovider tests/test_rllib.py
