#!/usr/bin/env bash
# HTP's learned perception from nothing: train episodes, frames (train and val houses), the three modules,
# their shipped checkpoints and cards (docs/models/). Every step resumes where it stopped: run it again.
#   experiments/train_perception.sh                 # CPU defaults, about 2-3 hours on 2 cores
#   WORKERS=16 DEVICE=cuda experiments/train_perception.sh
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh >/dev/null
# shellcheck disable=SC1091
. "${MJHOT_VENV:-.venv}/bin/activate"
export MUJOCO_GL=egl MESA_SHADER_CACHE_DISABLE=true
W="${WORKERS:-2}"
DEVICE="${DEVICE:-cpu}"
EPISODES=data/episodes/train_perception.json.gz
# 120 more train episodes in 60 train houses disjoint from train_mini's (house indices 6-25 of each size).
[ -f "$EPISODES" ] || mjhot generate --split train --level default --houses small=20,medium=20,large=20 \
  --episodes-per-house 2 --first-house 6 --distractors 8 --workers "$W" --name train_perception --out "$EPISODES"
mjhot collect --dataset train_mini --out data/perception/train --workers "$W"
mjhot collect --dataset "$EPISODES" --out data/perception/train_more --frames 8000 --every 6 --workers "$W"
mjhot collect --dataset val_mini --out data/perception/val --frames 3000 --every 6 --workers "$W"
for module in closeness exploration autoencoder; do
  mjhot train "$module" --device "$DEVICE" --export
done
