#!/usr/bin/env bash
# Set up and run the main job on the defaults shipped in the repo: HTP-NearestFrontier (the paper's
# hierarchical agent with its non-learned modules, no ground truth inside) over the shipped standard
# Long-HOT set, with the paper-style table, per-episode results and two Fig. 4-style episode videos.
# The oracle upper bound on the same set: mjhot evaluate --agent oracle --out runs/oracle.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mjhot evaluate --agent htp-nearest --dataset standard --stride 4 --workers "${WORKERS:-2}" --video 2 --out runs/main
echo "tables: runs/main/summary.md (.csv, .json); episodes: runs/main/results.jsonl; videos: runs/main/videos/"
