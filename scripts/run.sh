#!/usr/bin/env bash
# Set up and run the main job on the defaults shipped in the repo: a headless video of the robot walking
# a large generated house (RGB, depth, top-down map) and the house's map, written to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
mkdir -p out
mjhot house --seed 0 --size large --out out
mjhot render --seed 0 --size large --steps 300 --out out/walk_large_0.mp4
echo "wrote out/walk_large_0.mp4 and out/house_large_0_map.png"
