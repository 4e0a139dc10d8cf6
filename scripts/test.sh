#!/usr/bin/env bash
# Set up (scripts/setup.sh) and run the test suite. Extra arguments go to pytest, e.g. `-m slow`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# The viewer test drives the dm_control viewer on a virtual screen.
if ! command -v Xvfb >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  (apt-get update -qq && apt-get install -y -qq xvfb >/dev/null) || echo "could not install Xvfb: the viewer test will skip"
fi
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true SB3_LOGDIR="${TMPDIR:-/tmp}/mjhot-sb3"
# One torch thread per pytest worker (-n 2 below): two workers with a thread per core each spin on each other's
# cores in the training tests (`policies.learned.training.base.cores` reads it; 75 s -> 55 s measured).
# --dist loadgroup keeps the tests marked xdist_group, which share a collected fixture, on one worker.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
ruff check mjhot planners policies scripts tests experiments
python -m pytest -n 2 --dist loadgroup -q -p no:cacheprovider --durations=15 "$@"
