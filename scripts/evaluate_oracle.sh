#!/usr/bin/env bash
# The oracle (upper bound, and a check that every shipped episode is solvable) on the shipped test sets under
# the benchmark's look (realistic visuals, the episodes' distractors), then the same episodes without their
# distractors (ORACLE_STRIDE: every S-th episode, 1 = all); summaries go to docs/results/ for the README
# (python scripts/readme_figures.py).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mkdir -p docs/results
W="${WORKERS:-2}"
for set in standard large_default large_hard large_harder; do
  mjhot evaluate --agent oracle --dataset "$set" --workers "$W" --out "runs/oracle_$set"
  cp "runs/oracle_$set/summary.json" "docs/results/oracle_$set.json"
done
for set in standard large_default large_hard large_harder; do
  mjhot evaluate --agent oracle --dataset "$set" --no-distractors --stride "${ORACLE_STRIDE:-1}" --workers "$W" \
    --out "runs/oracle_${set}_no_distractors"
  cp "runs/oracle_${set}_no_distractors/summary.json" "docs/results/oracle_${set}_no_distractors.json"
done
