#!/usr/bin/env bash
# The real Stewart platform, calibrated: import the motion-capture file, identify on the odd
# data rows, validate on the even ones, with and without the actuator gains (docs/gains.md).
#
#   bash examples/stewart_mocap/run.sh [PKMCAL] [WORK_FOLDER]
# (defaults: build/bin/pkmcal, a temporary folder). Prints the held-out errors of both.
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
for variant in plain gains; do
  flags=()
  if [ "$variant" = gains ]; then flags=(--gains); fi
  "$P" calibrate --model "$HERE/design.json" --data "$WORK/odd.csv" "${flags[@]}" \
    --out "$WORK/cal_$variant.json" --report "$WORK/report_$variant.json" >/dev/null
  echo "== held out (even rows), calibrated ${flags[*]:-without --gains}"
  "$P" validate --model "$WORK/cal_$variant.json" --data "$WORK/even.csv"
done
echo "models and reports in $WORK"
