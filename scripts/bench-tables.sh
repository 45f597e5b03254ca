#!/usr/bin/env bash
# Regenerates the tables of docs/benchmarks.md: the four calibration methods and every
# optimizer on the seed's 216-pose experiment, then scaling with the number of poses
# (27 to ~1e5) and with tracker noise (0 to 50 um). Long: run it on a quiet machine, not in CI.
#   scripts/bench-tables.sh [build-dir] > tables.md
set -euo pipefail
build=${1:-build}
pk=$(realpath "$build/bin/pkmcal")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$pk" init 3-PRS --out nominal.json >/dev/null

simulate() {  # levels noise prefix
  "$pk" simulate --model nominal.json --perturb 1e-3 --noise "$2" --grid "$1" --seed 1 \
    --out "$3-id.csv" --split-out "$3-val.csv" --truth-out "$3-truth.json" 2>/dev/null
}

table() {  # title, then bench rows on stdin -> markdown
  python3 -c '
import json, sys
title = sys.argv[1]
rows = [json.loads(line) for line in sys.stdin if line.strip()]
print(f"\n### {title}\n")
print("| method | optimizer | median time [us] | iterations | evaluations | final RMS [m] | position mean / max [m] | orientation mean / max [rad] | status |")
print("|---|---|---:|---:|---:|---:|---|---|---|")
def e(v): return "-" if v is None else f"{v:.3e}"
for r in rows:
    print(f"| {r[\"method\"]} | {r[\"optimizer\"]} | {r[\"median_us\"]:.1f} | {r[\"iterations\"]} | {r[\"evaluations\"]} | {e(r[\"final_rms_m\"])} | {e(r[\"position_error_mean_m\"])} / {e(r[\"position_error_max_m\"])} | {e(r[\"orientation_error_mean_rad\"])} / {e(r[\"orientation_error_max_rad\"])} | {r[\"status\"]} |")
' "$1"
}

echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%Y-%m-%d)."

simulate 6 5e-6 seed
echo
echo "Noise floor (the true machine on the validation rows): $("$pk" validate --model seed-truth.json --data seed-val.csv --json | python3 -c 'import json,sys; j=json.load(sys.stdin); print("position %.3e m, orientation %.3e rad" % (j["position_error_m"]["mean"], j["orientation_error_rad"]["mean"]))')."
"$pk" bench --model nominal.json --data seed-id.csv --validate seed-val.csv --json --repeat 21 \
  | table "The seed's experiment: 108 identify / 108 validate poses, 5 um noise, every method and optimizer (median of 21 runs)"

methods=(--method two-step --method two-step+refine --method simultaneous --method full-pose)
for levels in 3 6 10 22 47; do
  simulate "$levels" 5e-6 "n$levels"
  repeat=$([ "$levels" -ge 22 ] && echo 3 || echo 11)
  "$pk" bench --model nominal.json --data "n$levels-id.csv" --validate "n$levels-val.csv" --json \
    --repeat "$repeat" "${methods[@]}" --optimizer gauss-newton --optimizer levenberg-marquardt
done | python3 -c '
import json, sys
rows = [json.loads(l) for l in sys.stdin if l.strip()]
print("\n### Scaling with the number of poses (5 um noise; Gauss-Newton and Levenberg-Marquardt)\n")
print("| identify poses | method | optimizer | median time [us] | time per pose [us] | iterations | position mean [m] | orientation mean [rad] | status |")
print("|---:|---|---|---:|---:|---:|---:|---:|---|")
for r in rows:
    n = r["identify_poses"]
    print(f"| {n} | {r[\"method\"]} | {r[\"optimizer\"]} | {r[\"median_us\"]:.0f} | {r[\"median_us\"]/n:.2f} | {r[\"iterations\"]} | {r[\"position_error_mean_m\"]:.3e} | {r[\"orientation_error_mean_rad\"]:.3e} | {r[\"status\"]} |")
'

for noise in 0 5e-6 2e-5 5e-5; do
  simulate 6 "$noise" "s$noise"
  floor=$("$pk" validate --model "s$noise-truth.json" --data "s$noise-val.csv" --json)
  "$pk" bench --model nominal.json --data "s$noise-id.csv" --validate "s$noise-val.csv" --json \
    --repeat 11 "${methods[@]}" --optimizer gauss-newton --optimizer levenberg-marquardt \
    | python3 -c '
import json, sys
floor = json.loads(sys.argv[2])
for l in sys.stdin:
    r = json.loads(l)
    r["noise"] = float(sys.argv[1]); r["floor_p"] = floor["position_error_m"]["mean"]; r["floor_o"] = floor["orientation_error_rad"]["mean"]
    print(json.dumps(r))' "$noise" "$floor"
done | python3 -c '
import json, sys
rows = [json.loads(l) for l in sys.stdin if l.strip()]
print("\n### Robustness to tracker noise (108 identify / 108 validate poses)\n")
print("| noise sigma [m] | method | optimizer | median time [us] | position mean [m] (floor) | orientation mean [rad] (floor) | status |")
print("|---:|---|---|---:|---|---|---|")
for r in rows:
    print(f"| {r[\"noise\"]:g} | {r[\"method\"]} | {r[\"optimizer\"]} | {r[\"median_us\"]:.0f} | {r[\"position_error_mean_m\"]:.3e} ({r[\"floor_p\"]:.2e}) | {r[\"orientation_error_mean_rad\"]:.3e} ({r[\"floor_o\"]:.2e}) | {r[\"status\"]} |")
'
