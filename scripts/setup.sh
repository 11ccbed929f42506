#!/usr/bin/env bash
# Idempotent set-up of SCBW: a virtual environment with the pinned dependencies and the
# project's packages installed in editable mode. Re-runs only when an input changed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
STAMP="$VENV/.scbw-setup"
PY="${SCBW_PYTHON:-python3}"
PACKAGES=(scbw_core scbw_body scbw_spinal scbw_supraspinal scbw_bringup)

fingerprint() {
  { cat "$ROOT/requirements.txt" "$ROOT/scripts/setup.sh"
    for p in "${PACKAGES[@]}"; do cat "$ROOT/ros2_ws/src/$p/setup.py"; done; } | sha256sum | cut -d' ' -f1
}

want="$(fingerprint)"
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$want" && -x "$VENV/bin/python" ]]; then
  exit 0
fi

echo "scbw: setting up $VENV (first use, or its inputs changed) ..." >&2
if ! "$PY" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)'; then
  echo "scbw: error: Python >= 3.11 is needed ($PY is $("$PY" --version 2>&1))" >&2
  exit 1
fi
[[ -x "$VENV/bin/python" ]] || "$PY" -m venv "$VENV"
pip_install() {  # pip, without this machine's notes about absent local package mirrors
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$@" \
    2> >(grep -v '^WARNING: Location .* is ignored' >&2)
}
pip_install -r "$ROOT/requirements.txt"
for p in "${PACKAGES[@]}"; do
  pip_install --no-deps --no-build-isolation -e "$ROOT/ros2_ws/src/$p"
done
echo "$want" > "$STAMP"
echo "scbw: set-up done" >&2
