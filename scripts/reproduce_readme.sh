#!/usr/bin/env bash
# Rerun every figure of the README on the code in the tree, then rewrite the README's blocks and check them.
# Order keeps the timings honest: the benchmarks first, one at a time (run them on an otherwise idle
# machine), then the evaluations (2 workers), then the world validation (VALIDATE houses per size class,
# 10,000 by default: about half an hour on 2 cores). Knobs for a shorter run, all recorded in the tables'
# commands: HTP_STRIDE / ORACLE_STRIDE (every S-th test episode; 1 = all 200 per set, many hours for HTP on
# 2 cores), ABLATIONS=0, VALIDATE=0 (mark the skipped blocks "kept: REASON", or the check below fails).
# Results record the commit of the code that made them, so the code must be committed first.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
if ! python -c "import sys; from mjhot.bench.common import code_version; sys.exit(bool(code_version()['dirty']))"; then
  echo "reproduce_readme.sh: commit the code first (results record the commit that made them)" >&2
  exit 1
fi
W="${WORKERS:-2}"
mjhot bench world --out docs/bench/world.json
mjhot bench task --out docs/bench/task.json
mjhot bench htp --out docs/bench/htp.json
python -m planners.bench_houses --out docs/bench/planners.json
mjhot evaluate --task pointnav --workers "$W" --out docs/bench/pointnav.json
mjhot media
# The evaluations start anew (a resume refuses runs made by other code); the last runs move to
# runs/previous/ for scripts/compare_runs.py.
mkdir -p runs/previous
for d in runs/oracle_* runs/htp_*; do
  [ -e "$d" ] || continue
  rm -rf "runs/previous/$(basename "$d")"
  mv "$d" runs/previous/
done
WORKERS="$W" ORACLE_STRIDE="${ORACLE_STRIDE:-1}" scripts/evaluate_oracle.sh
WORKERS="$W" HTP_STRIDE="${HTP_STRIDE:-1}" ABLATIONS="${ABLATIONS:-1}" scripts/evaluate_htp.sh
# VALIDATE=0 skips the validation (when the house generator and the MJCF are unchanged since its run; mark
# its README block "kept: REASON" then, or the check below fails).
if [ "${VALIDATE:-10000}" != 0 ]; then
  for size in small medium large; do
    mjhot bench world --validate "${VALIDATE:-10000}" --sizes "$size" --workers "$W" \
      --out "docs/bench/world_validate_$size.json"
  done
fi
python scripts/readme_figures.py
python scripts/readme_figures.py --check
