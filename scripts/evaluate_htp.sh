#!/usr/bin/env bash
# HTP-NearestFrontier (no ground truth inside the agent) and the paper's variants on the shipped test sets under the benchmark's look,
# the same episodes under flat visuals, and on the val episodes (its thresholds were fitted on train and val:
# mjhot calibrate); then the appendix A.1 ablations, in the order of the paper's appendix Fig. 1,
# of the colour HTP-NearestFrontier and of HTP-GCN (as the paper); then videos of two typical failures
# (mjhot failures). HTP_STRIDE: every S-th test episode (1 = all 200 per set; the sets are grouped by house, so a stride samples every house).
# Summaries go to docs/results/ for the README (python scripts/readme_figures.py).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mkdir -p docs/results
W="${WORKERS:-2}"
S="${HTP_STRIDE:-1}"
for set in standard large_default large_hard large_harder; do
  mjhot evaluate --agent htp-nearest --dataset "$set" --stride "$S" --workers "$W" --out "runs/htp_$set"
  cp "runs/htp_$set/summary.json" "docs/results/htp_$set.json"
done
# The paper's three variants (the shipped learned closeness and PPO object navigation, policies/learned; they
# differ in the frontier scorer) on the same episodes; HTP_PAPER=0 skips them.
if [ "${HTP_PAPER:-1}" != 0 ]; then
  for agent in htp-nearest-paper htp-cnn htp-gcn; do
    name="htp_${agent#htp-}"; name="${name//-/_}"
    for set in standard large_default large_hard large_harder; do
      mjhot evaluate --agent "$agent" --dataset "$set" --stride "$S" --workers "$W" --out "runs/${name}_$set"
      cp "runs/${name}_$set/summary.json" "docs/results/${name}_$set.json"
    done
  done
fi
for set in standard large_default large_hard large_harder; do
  mjhot evaluate --agent htp-nearest --dataset "$set" --stride "$S" --visuals flat --workers "$W" \
    --out "runs/htp_${set}_flat"
  cp "runs/htp_${set}_flat/summary.json" "docs/results/htp_${set}_flat.json"
done
mjhot evaluate --agent htp-nearest --dataset val_mini --workers "$W" --out runs/htp_val_mini
cp runs/htp_val_mini/summary.json docs/results/htp_val_mini.json

mjhot failures runs/htp_standard --n 2 --media docs/media
if [ "${ABLATIONS:-1}" != 0 ]; then
  for preset in no_graph random_closeness random_exploration random_object_nav; do
    mjhot evaluate --agent htp --config "$preset" --dataset standard --stride "$S" --workers "$W" \
      --out "runs/htp_ablation_$preset"
    cp "runs/htp_ablation_$preset/summary.json" "docs/results/ablation_$preset.json"
  done
  # The same four on HTP-GCN, as the paper ablates (appendix A.1): its preset with each ablation preset's
  # settings over it (read from policies.htp.PRESETS, their one home).
  gcn_kwargs() {
    python -c "import json, sys; from policies.htp import PRESETS
print(json.dumps({'config': {'preset': 'gcn', **PRESETS[sys.argv[1]]}}))" "$1"
  }
  for preset in no_graph random_closeness random_exploration random_object_nav; do
    mjhot evaluate --agent htp --agent-kwargs "$(gcn_kwargs "$preset")" --dataset standard \
      --stride "$S" --workers "$W" --out "runs/ablation_gcn_$preset"
    cp "runs/ablation_gcn_$preset/summary.json" "docs/results/ablation_gcn_$preset.json"
  done
  # The graph's memory matters most where objects are far apart: w/o graph on the large default set too.
  mjhot evaluate --agent htp --config no_graph --dataset large_default --stride "$S" --workers "$W" \
    --out runs/htp_ablation_large_default_no_graph
  cp runs/htp_ablation_large_default_no_graph/summary.json docs/results/ablation_large_default_no_graph.json
  mjhot evaluate --agent htp --agent-kwargs "$(gcn_kwargs no_graph)" --dataset large_default --stride "$S" --workers "$W" \
    --out runs/ablation_gcn_large_default_no_graph
  cp runs/ablation_gcn_large_default_no_graph/summary.json docs/results/ablation_gcn_large_default_no_graph.json
fi
