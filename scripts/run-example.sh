#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job: the 3-PRS reference example (the
# seed's experiment in simulation, with a table beside the seed's figures), then the same
# calibration through the command line on the example data in examples/data.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh build
echo "== examples/3prs_reference"
build/bin/3prs_reference
echo
echo "== The command line on examples/data (made by examples/data/make-data.sh)"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
data=examples/data
# The whole plan (the seed's two steps, then the joint refinement), with the held-out errors
# on the validation rows printed after the table (docs/calibration.md).
build/bin/pkmcal calibrate --model "$data/nominal.json" --data "$data/identify.csv" \
  --out "$out/calibrated.json" --report "$out/report.json" --validate "$data/validate.csv"
echo
echo "-- the nominal model on the validation rows (what an uncalibrated controller gets):"
build/bin/pkmcal validate --model "$data/nominal.json" --data "$data/validate.csv"
echo "-- the true machine on the same rows (the noise floor):"
build/bin/pkmcal validate --model "$data/truth-model.json" --data "$data/validate.csv"
