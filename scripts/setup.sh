#!/usr/bin/env bash
# Create .venv if missing and install mjhot with the tested versions (constraints.txt).
# torch goes first and pinned: an unpinned torch pulls a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${MJHOT_VENV:-.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
# shellcheck disable=SC1091
. "$VENV/bin/activate"
pip() { python -m pip --disable-pip-version-check -q "$@" 2>&1 | grep -v "^WARNING: Location" || true; }
pip install "torch==2.13.0"
pip install -c constraints.txt -e ".[planning,learning,test]"
python -c "import mjhot, torch, dm_control, ompl; print('mjhot', mjhot.__version__, '| torch', torch.__version__)"
