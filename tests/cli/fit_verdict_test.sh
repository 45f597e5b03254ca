#!/usr/bin/env bash
# calibrate's --fix, --prior, --sigma, --sigma-rad and --sd-tolerance on the command line
# (docs/fit-verdict.md): bad values are usage errors naming the option, names that match no
# block are refused, a fixed block keeps the model's value, and the verdict on the example data
# (5 um per reflector coordinate, examples/data/make-data.sh) is consistent at 5 um and names a
# stage and limb at a third of it.
#
#   bash tests/cli/fit_verdict_test.sh PATH_TO_PKMCAL DATA_DIR
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL DATA_DIR" >&2
  exit 2
fi
PKMCAL=$1
DATA=$2
. "$(dirname "$0")/lib.sh"
test_setup fitverdict
NOMINAL=$DATA/nominal.json
POINTS=$DATA/identify_points.csv
CAL=$WORK/cal.json

for bad in "--prior limb1.l=0" "--prior limb1.l=nan" "--prior limb1.l" "--sigma -1" \
  "--sigma inf" "--sigma-rad 1e-5" "--sd-tolerance 0"; do
  option=${bad%% *}
  # shellcheck disable=SC2086
  expect_fail 2 "calibrate $bad: a usage error naming $option" "$(re "$option")" -- \
    "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" $bad
done
[ ! -e "$CAL" ] && pass "usage errors write nothing" || fail "usage errors write nothing" "$CAL exists"
expect_fail 1 "calibrate --fix limb9.l: no such block, exit 1" "--fix 'limb9\.l'" "limb1\.n" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" --fix limb9.l
expect_fail 1 "calibrate --prior 'x*=1': no such block, exit 1" "--prior 'x\*'" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" --prior 'x*=1'
[ ! -e "$CAL" ] && pass "refused names write nothing" || fail "refused names write nothing" "$CAL exists"

# A fixed link length is the model's: every limb's l is the nominal link_length.
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" --refine \
  --fix 'limb*.l' --report "$WORK/fix.json"
if [ "$STATUS" = 0 ] && message=$(json_holds "$CAL" "
l = json.load(open('$NOMINAL'))['nominal']['link_length']
assert [limb['l'] for limb in j['identified']['limbs']] == [l, l, l], j['identified']['limbs']"); then
  pass "calibrate --fix 'limb*.l': the identified link lengths are the nominal ones"
else
  fail "calibrate --fix 'limb*.l': the identified link lengths are the nominal ones" \
    "exit $STATUS; ${message:-} $(stderr_text)"
fi
if message=$(json_holds "$WORK/fix.json" "
fixed = j['fit']['fixed']
assert sorted((f['stage'], f['limb']) for f in fixed) == sorted(
    (s, k) for s in ('planar-linkages', 'limb-refinement') for k in (1, 2, 3)), fixed
assert all(f['blocks'] == ['limb%d.l' % f['limb']] for f in fixed), fixed"); then
  pass "calibrate --fix: the report's fit.fixed names the blocks per stage and limb"
else
  fail "calibrate --fix: the report's fit.fixed names the blocks per stage and limb" "$message"
fi

# The verdict: consistent with the noise the data were made with; 3x too small is not.
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" --refine --sigma 5e-6 \
  --report "$WORK/v.json"
grep -q "^verdict: the residuals are consistent with the declared noise" "$OUT" \
  && pass "calibrate --sigma 5e-6: consistent" \
  || fail "calibrate --sigma 5e-6: consistent" "exit $STATUS; $(head -c 600 "$OUT")"
if message=$(json_holds "$WORK/v.json" "
f = j['fit']
assert f['noise_declared'] and f['consistent'] is True, f
assert all(0.75 < t['ratio'] < 1.33 for t in f['noise']), f['noise']"); then
  pass "calibrate --sigma 5e-6: the report's fit.noise ratios near 1"
else
  fail "calibrate --sigma 5e-6: the report's fit.noise ratios near 1" "$message"
fi
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$POINTS" --out "$CAL" --refine --sigma 1.6e-6
grep -Eq "^verdict: the residuals are [0-9.]+x the declared noise in stage '[a-z-]+', limb [123] .*blunders or errors the model does not have" "$OUT" \
  && pass "calibrate --sigma 1.6e-6: inconsistent, naming stage and limb" \
  || fail "calibrate --sigma 1.6e-6: inconsistent, naming stage and limb" "$(head -c 600 "$OUT")"
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$CAL" --sigma 5e-6
grep -q "^verdict: pose-form data: declare the orientation noise too (--sigma-rad)" "$OUT" \
  && pass "calibrate --sigma on pose-form data without --sigma-rad: says so" \
  || fail "calibrate --sigma on pose-form data without --sigma-rad: says so" "$(head -c 600 "$OUT")"
finish
