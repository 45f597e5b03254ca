#!/usr/bin/env bash
# Regenerates the tables of docs/benchmarks.md: the four calibration methods and every
# optimizer on the seed's 216-pose experiment, then scaling with the number of poses
# (27 to ~1e5) and with tracker noise (0 to 50 um). Long: run it on a quiet machine, not in CI.
#   scripts/bench-tables.sh [build-dir] > tables.md
set -euo pipefail
build=${1:-build}
pk=$(realpath "$build/bin/pkmcal")
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$pk" init 3-PRS --out nominal.json >/dev/null

simulate() {  # levels noise prefix
  "$pk" simulate --model nominal.json --perturb 1e-3 --noise "$2" --grid "$1" --seed 1 \
    --out "$3-id.csv" --split-out "$3-val.csv" --truth-out "$3-truth.json" 2>/dev/null
}

table() { python3 "$here/bench_tables.py" methods "$1"; }

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d)."

simulate 6 5e-6 seed
echo
echo "Noise floor (the true machine on the validation rows): $("$pk" validate --model seed-truth.json --data seed-val.csv --json | python3 -c 'import json,sys; j=json.load(sys.stdin); print("position %.3e m, orientation %.3e rad" % (j["position_error_m"]["mean"], j["orientation_error_rad"]["mean"]))')."
"$pk" bench --model nominal.json --data seed-id.csv --validate seed-val.csv --json --repeat 5 \
  | table "The seed's experiment: 108 identify / 108 validate poses, 5 um noise, every method and optimizer (median of 5 runs)"

methods=(--method two-step --method two-step+refine --method simultaneous --method full-pose)
"$pk" bench --model nominal.json --data seed-id.csv --validate seed-val.csv --json --repeat 51 \
  "${methods[@]}" --optimizer gauss-newton --optimizer levenberg-marquardt \
  | python3 "$here/bench_tables.py" ratios
if command -v valgrind >/dev/null; then
  # Instructions executed per calibration: a machine-independent cross-check of the ratios.
  echo
  echo "Instructions per calibration (valgrind --tool=callgrind, inside RunCalibrationMethod, mean of 3 runs):"
  echo
  for c in two-step:gauss-newton two-step+refine:gauss-newton full-pose:levenberg-marquardt; do
    valgrind --tool=callgrind --callgrind-out-file=cg.out \
      --toggle-collect='pkmcal::RunCalibrationMethod*' "$pk" bench --model nominal.json \
      --data seed-id.csv --validate seed-val.csv --json --repeat 3 --method "${c%%:*}" \
      --optimizer "${c#*:}" >/dev/null 2>&1
    echo "- ${c%%:*}, ${c#*:}: $(awk '/^summary:/ {printf "%.2f M", $2 / 3e6}' cg.out)"
  done
fi

for levels in 3 6 10 22 47; do
  simulate "$levels" 5e-6 "n$levels"
  repeat=$([ "$levels" -ge 22 ] && echo 5 || echo 9)
  # One process per method: at 1e5 poses the joint methods' Jacobians (tens of MB) would
  # leave the allocator in a state that taxes the next case in the same process.
  for method in two-step two-step+refine simultaneous full-pose; do
    "$pk" bench --model nominal.json --data "n$levels-id.csv" --validate "n$levels-val.csv" \
      --json --repeat "$repeat" --method "$method" --optimizer gauss-newton \
      --optimizer levenberg-marquardt
  done
done | python3 "$here/bench_tables.py" scaling

for noise in 0 5e-6 2e-5 5e-5; do
  simulate 6 "$noise" "s$noise"
  floor=$("$pk" validate --model "s$noise-truth.json" --data "s$noise-val.csv" --json)
  "$pk" bench --model nominal.json --data "s$noise-id.csv" --validate "s$noise-val.csv" --json \
    --repeat 5 "${methods[@]}" --optimizer gauss-newton --optimizer levenberg-marquardt \
    | python3 -c '
import json, sys
floor = json.loads(sys.argv[2])
for l in sys.stdin:
    r = json.loads(l)
    r["noise"] = float(sys.argv[1]); r["floor_p"] = floor["position_error_m"]["mean"]; r["floor_o"] = floor["orientation_error_rad"]["mean"]
    print(json.dumps(r))' "$noise" "$floor"
done | python3 "$here/bench_tables.py" noise

for mechanism in 3-PRS 3-RPS 6-UPS; do
  "$pk" init "$mechanism" --out "small-$mechanism.json" >/dev/null
  for seed in 1 2 3 4 5 6 7 8 9 10; do
    "$pk" simulate --model "small-$mechanism.json" --perturb 1e-3 --noise 5e-6 --grid 4 \
      --seed "$seed" --out small-id.csv --split-out small-val.csv --truth-out small-truth.json \
      2>/dev/null
    floor=$("$pk" validate --model small-truth.json --data small-val.csv --json | python3 -c '
import json, sys; j = json.load(sys.stdin)
print(json.dumps({k: j[k]["mean"] for k in ("position_error_m", "orientation_error_rad")}))')
    "$pk" bench --model "small-$mechanism.json" --data small-id.csv --validate small-val.csv \
      --json --repeat 3 --method two-step --method two-step+refine --optimizer gauss-newton \
      | python3 -c '
import json, sys
floor = json.loads(sys.argv[3])
for l in sys.stdin:
    r = json.loads(l)
    r["mechanism"] = sys.argv[1]; r["seed"] = int(sys.argv[2])
    r["floor_p"] = floor["position_error_m"]; r["floor_o"] = floor["orientation_error_rad"]
    print(json.dumps(r))' "$mechanism" "$seed" "$floor"
  done
done | python3 "$here/bench_tables.py" small
