#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: validating the nominal 3-PRS and
# the true machine on the example data (examples/data, made by examples/data/make-data.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh build >/dev/null
data=examples/data
echo "== The nominal model on the validation rows: what an uncalibrated controller gets"
build/bin/pkmcal validate --model "$data/nominal.json" --data "$data/validate.csv"
echo
echo "== The true machine on the same rows: the noise floor (5 um per reflector coordinate)"
build/bin/pkmcal validate --model "$data/truth-model.json" --data "$data/validate.csv"
