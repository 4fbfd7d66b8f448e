#!/usr/bin/env bash
# The main job on a fresh machine: install voxrs into ./.venv (release build) and run the
# shipped [i:] case on its defaults. Until the coupled simulation exists, that is what the
# project can compute for the case: the vocal fold's natural frequencies and the vocal
# tract's formants (`voxrs modal`), and the figure of the model. Output goes to ./out.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q .
mkdir -p out
echo "voxrs: the coupled simulation is not implemented yet; running the modal analysis of cases/vowel_i.toml"
voxrs modal cases/vowel_i.toml
voxrs modal cases/vowel_i.toml --json > out/vowel_i_modal.json
voxrs figure cases/vowel_i.toml --out out/vowel_i_model.png
echo "wrote out/vowel_i_modal.json and out/vowel_i_model.png"
