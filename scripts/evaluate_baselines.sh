#!/usr/bin/env bash
# The paper's learned baselines (NoMap, OracleMap (Occ), OracleMap (Occ+Obj), OracleMap-Waypoints; their
# shipped checkpoints, policies/learned/checkpoints) on the shipped test sets, on the same episodes as
# scripts/evaluate_htp.sh (HTP_STRIDE: every S-th episode; the sets are grouped by house). BASELINES: which
# (default: every baseline with a shipped checkpoint); SETS: which test sets (default: all four). Summaries go
# to docs/results/baseline_<name>_<set>.json for the README's Table 2 / Table 3 block
# (python scripts/readme_figures.py).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mkdir -p docs/results
W="${WORKERS:-2}"
S="${HTP_STRIDE:-1}"
ALL="nomap oraclemap-occ oraclemap-occobj oraclemap-waypoints"
if [ -z "${BASELINES:-}" ]; then
  BASELINES=""
  for b in $ALL; do
    [ -f "policies/learned/checkpoints/$b.pt" ] && BASELINES="$BASELINES $b"
  done
fi
for agent in $BASELINES; do
  name="${agent//-/_}"
  for set in ${SETS:-standard large_default large_hard large_harder}; do
    mjhot evaluate --agent "$agent" --dataset "$set" --stride "$S" --workers "$W" --out "runs/baseline_${name}_$set"
    cp "runs/baseline_${name}_$set/summary.json" "docs/results/baseline_${name}_$set.json"
  done
done
# Table A.1: a PICKUP of no target object ends the episode (--wrong-pickup-terminates), the baselines and
# HTP-GCN on the standard set (A1=0 skips; A1_AGENTS: which agents instead).
if [ "${A1:-1}" != 0 ]; then
  for agent in ${A1_AGENTS:-$BASELINES htp-gcn}; do
    name="${agent//-/_}"
    mjhot evaluate --agent "$agent" --dataset standard --stride "$S" --wrong-pickup-terminates --workers "$W" \
      --out "runs/a1_${name}_standard"
    cp "runs/a1_${name}_standard/summary.json" "docs/results/a1_${name}_standard.json"
  done
fi
