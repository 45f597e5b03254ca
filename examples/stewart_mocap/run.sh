#!/usr/bin/env bash
# The real Stewart platform, calibrated: import the motion-capture file, identify on the odd
# data rows, validate on the even ones -- the design model before, then calibrations with the
# nominal leg ratios, with the actuator gains (docs/gains.md), and with the gains and the
# robust procedure for blunders (docs/robust.md).
#
#   bash examples/stewart_mocap/run.sh [PKMCAL] [WORK_FOLDER]
# (defaults: build/bin/pkmcal, a temporary folder). Prints the held-out errors of each, beside
# the scatter the data show (each leg's sphere-fit residual, RMS over the legs).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
P=${1:-build/bin/pkmcal}
WORK=${2:-$(mktemp -d)}
mkdir -p "$WORK"
"$P" import --data "$HERE/poses_108.csv" --map "$HERE/map.json" --out "$WORK/imported.csv"
# The first two lines (a comment and the header) go to both halves.
awk -v odd="$WORK/odd.csv" -v even="$WORK/even.csv" \
  'NR<=2{print > odd; print > even; next} {n++; print > (n % 2 ? odd : even)}' \
  "$WORK/imported.csv"
echo "== held out (even rows), the design model before calibration"
"$P" validate --model "$HERE/design.json" --data "$WORK/even.csv"
for variant in plain gains robust; do
  flags=()
  case $variant in
    gains) flags=(--gains) ;;
    robust) flags=(--gains --robust) ;;
  esac
  "$P" calibrate --model "$HERE/design.json" --data "$WORK/odd.csv" "${flags[@]}" \
    --out "$WORK/cal_$variant.json" --report "$WORK/report_$variant.json" \
    >"$WORK/calibrate_$variant.txt"
  echo "== held out (even rows), calibrated ${flags[*]:-with the nominal leg ratios}"
  "$P" validate --model "$WORK/cal_$variant.json" --data "$WORK/even.csv"
  # The data's own scatter: the final RMS residual of each leg's sphere fit (m).
  awk '$1 == "leg-spheres" { s += $5 * $5; n++ }
       END { if (n) printf "scatter of the data: %.3e m RMS sphere-fit residual over %d legs\n",
             sqrt(s / n), n }' "$WORK/calibrate_$variant.txt"
done
echo "models, reports and calibrate tables in $WORK"
