#!/usr/bin/env bash
# HTP-NearestFrontier (no ground truth inside the agent) on the shipped test sets, then the appendix A.1
# ablations that need no learning on the standard set, in the order of the paper's appendix Fig. 1.
# Summaries go to docs/results/ for the README (python scripts/readme_figures.py); two Fig. 4-style videos
# of each run stay under runs/htp_*/videos/.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mkdir -p docs/results
W="${WORKERS:-2}"
for set in standard large_default large_hard large_harder; do
  mjhot evaluate --agent htp-nearest --dataset "$set" --workers "$W" --video 2 --out "runs/htp_$set"
  cp "runs/htp_$set/summary.json" "docs/results/htp_$set.json"
done
for preset in no_graph random_closeness random_exploration random_object_nav; do
  mjhot evaluate --agent htp --config "$preset" --dataset standard --workers "$W" --video 1 --out "runs/htp_ablation_$preset"
  cp "runs/htp_ablation_$preset/summary.json" "docs/results/ablation_$preset.json"
done
# The graph's memory matters most where objects are far apart: w/o graph on the large default set too.
mjhot evaluate --agent htp --config no_graph --dataset large_default --workers "$W" --video 1 \
  --out runs/htp_ablation_large_default_no_graph
cp runs/htp_ablation_large_default_no_graph/summary.json docs/results/ablation_large_default_no_graph.json
