#!/usr/bin/env bash
# The main job on a fresh machine: install voxrs into ./.venv (release build) and run the
# shipped [i:] case on its defaults: the vocal fold's natural frequencies and the vocal
# tract's formants (`voxrs modal`), the figure of the model, the coupled simulation
# (`voxrs run`, which replaces an earlier main job's run in out/vowel_i) and its report
# (`voxrs report`). Output goes to ./out.
#
# It says what it is doing: a line per stage, and the build's own progress (cargo's
# "Compiling ..." lines; the first build takes several minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
start=$(date +%s)
stage() { echo "== [main job +$(( $(date +%s) - start ))s] $*"; }

stage "1/5 Python environment in $root/.venv"
python3 -m venv .venv
# shellcheck disable=SC1091
. .venv/bin/activate
python -m pip install -q --upgrade pip
stage "2/5 installing the build tool and the runtime dependencies (maturin, numpy, matplotlib, h5py)"
python -m pip install -q "maturin>=1.5,<2" "numpy>=1.22" "matplotlib>=3.5" "h5py>=3.6"
stage "3/5 building voxrs (Rust, release profile; cargo's progress follows)"
rm -rf "$root/dist"
maturin build --release --locked -o "$root/dist"
stage "4/5 installing the wheel"
python -m pip install -q --force-reinstall --no-deps "$root"/dist/voxrs-*.whl
stage "5/5 running cases/vowel_i.toml: modal analysis, the model figure, then the coupled simulation on the case's defaults (0.2 s of compressible air, about 3 minutes on 2 cores: 174 s measured on 2026-12-17)"
mkdir -p out
voxrs modal cases/vowel_i.toml
voxrs modal cases/vowel_i.toml --json > out/vowel_i_modal.json
voxrs figure cases/vowel_i.toml --out out/vowel_i_model.png
voxrs run cases/vowel_i.toml --overwrite
voxrs report out/vowel_i
stage "done: wrote out/vowel_i_modal.json, out/vowel_i_model.png and out/vowel_i/ (result.h5, metrics.json, figures, sound.wav, report.md)"
cat <<EOF

To run voxrs yourself, activate the environment it was installed into:

    . $root/.venv/bin/activate
    voxrs --help
    voxrs modal cases/vowel_i.toml

or call it without activating: $root/.venv/bin/voxrs modal cases/vowel_i.toml
EOF
