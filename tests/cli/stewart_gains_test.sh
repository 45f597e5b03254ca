#!/usr/bin/env bash
# The real Stewart platform of examples/stewart_mocap, through the example's own script:
# `calibrate --gains` (odd rows identify, even rows validate) must beat the calibration that
# keeps the nominal leg ratios (1.90 mm / 5.85 mrad mean held out) and reach the builders'
# limb-wise fit with per-leg ratios (0.93 mm / 2.7 mrad) within a few per cent.
#
#   stewart_gains_test.sh PKMCAL EXAMPLE_DIR
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
P=$(absolute "$1")
EXAMPLE=$(absolute "$2")
test_setup stewart-gains
run bash "$EXAMPLE/run.sh" "$P" "$WORK/run"
if [ "$STATUS" -eq 0 ]; then pass "run.sh exits 0"; else fail "run.sh exits 0" "$(stderr_text)"; fi
for variant in plain gains; do
  expect_json "validate --json ($variant)" "assert j['fk_failures'] == 0 and j['poses'] == 54" -- \
    "$P" validate --model "$WORK/run/cal_$variant.json" --data "$WORK/run/even.csv" --json
  save_json "$variant"
done
expect_json "--gains beats the nominal ratios and reaches 0.93 mm / 2.7 mrad held out" "
g, p = saved['gains'], saved['plain']
pos, ori = g['position_error_m']['mean'], g['orientation_error_rad']['mean']
assert p['position_error_m']['mean'] > 1.8e-3 and p['orientation_error_rad']['mean'] > 5.5e-3, p
assert pos < 0.97e-3 and ori < 2.8e-3, (pos, ori)" -- cat "$WORK/gains.saved.json"
if json_holds "$WORK/run/cal_gains.json" "
gains = [leg['gain'] for leg in j['identified']['legs']]
assert len(gains) == 6 and all(0.9 < g < 1.1 for g in gains), gains
assert abs(gains[0] - 1) > 0.03, gains  # leg 1's nominal ratio is ~6 % off"; then
  pass "the identified model carries six gains"
else fail "the identified model carries six gains" "see cal_gains.json"; fi
finish
