#!/usr/bin/env bash
# Actuator gains through the command line (docs/gains.md): `simulate --perturb-gains`,
# `calibrate --gains`, the per-limb "gain" keys and the explicit nominal geometry, for one
# mechanism per run. The yardstick is independent of the code under test's calibration: the
# true machine (simulate --truth-out) validated on a second simulated file, made from the truth
# with another seed and grid, is the noise floor.
#
#   gains_test.sh PKMCAL MECHANISM [PLUGIN_DIR]    (PLUGIN_DIR for a plugin's mechanism)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
P=$(absolute "$1")
MECH=$2
PLUGIN=()
if [ -n "${3:-}" ]; then PLUGIN=(--plugin "$(absolute "$3")/pkmcal_test_plugin_6pus.so"); fi
test_setup gains
cd "$WORK"

case $MECH in
  6-UPS | 6-PUS) GRID=3 CHAIN=leg N=6 ;;
  *) GRID=6 CHAIN=limb N=3 ;;
esac
# A symmetric design parameter of the mechanism's nominal block.
case $MECH in
  linear-delta) SYMMETRIC=rail_radius ;;
  *) SYMMETRIC=base_radius ;;
esac

run "$P" init "$MECH" "${PLUGIN[@]}" --out m.json
if [ "$STATUS" -eq 0 ]; then pass "$MECH: init"; else fail "$MECH: init" "$(stderr_text)"; fi
# A machine with geometric errors and gain errors; 1 um tracker noise.
run "$P" simulate "${PLUGIN[@]}" --model m.json --perturb 2e-4 --perturb-gains 0.005 \
  --noise 1e-6 --seed 3 --grid $GRID --out id.csv --truth-out truth.json
if [ "$STATUS" -eq 0 ]; then pass "$MECH: simulate --perturb-gains"; else
  fail "$MECH: simulate --perturb-gains" "exit $STATUS: $(stderr_text)"; fi
if json_holds truth.json "
gains = [limb['gain'] for limb in j['identified']['${CHAIN}s']]
assert len(gains) == $N, gains
assert all(g != 1 and abs(g - 1) < 0.03 for g in gains), gains"; then
  pass "$MECH: --truth-out writes the true gains"
else fail "$MECH: --truth-out writes the true gains" "$(json_holds truth.json 'pass' 2>&1)"; fi
# --perturb alone leaves the gains at 1 (no gain key written).
run "$P" simulate "${PLUGIN[@]}" --model m.json --perturb 2e-4 --seed 3 --grid 2 \
  --out p.csv --truth-out p.json
if [ "$STATUS" -eq 0 ] && ! grep -q '"gain"' p.json; then pass "$MECH: --perturb leaves gains at 1"
else fail "$MECH: --perturb leaves gains at 1" "exit $STATUS; $(grep -c gain p.json) gain keys"; fi
# The held-out file: the truth measured again, other seed, other grid.
run "$P" simulate "${PLUGIN[@]}" --model truth.json --noise 1e-6 --seed 103 \
  --grid $((GRID - 1)) --out val.csv
[ "$STATUS" -eq 0 ] || fail "$MECH: held-out file" "exit $STATUS: $(stderr_text)"

expect_json "$MECH: the noise floor" "assert j['fk_failures'] == 0" -- \
  "$P" validate "${PLUGIN[@]}" --model truth.json --data val.csv --json
save_json floor
for gains in plain gains; do
  flag=()
  if [ $gains = gains ]; then flag=(--gains); fi
  expect_ok "$MECH: calibrate ${flag[*]:-(no --gains)}" -- "$P" calibrate "${PLUGIN[@]}" \
    --model m.json --data id.csv --refine "${flag[@]}" --out cal_$gains.json \
    --report report_$gains.json
  if [ $gains = gains ]; then
    if grep -Eq "^gains: ${CHAIN}1 [0-9.]+ \(sd [0-9.e-]+\)" "$OUT"; then
      pass "$MECH: calibrate --gains prints the gains"
    else fail "$MECH: calibrate --gains prints the gains" "$(tr '\n' '|' <"$OUT")"; fi
  fi
  expect_json "$MECH: validate ($gains)" "assert j['fk_failures'] == 0" -- \
    "$P" validate "${PLUGIN[@]}" --model cal_$gains.json --data val.csv --json
  save_json $gains
done
expect_json "$MECH: --gains reaches the floor held out (within 15 %); without, far above" "
floor = saved['floor']['position_error_m']['rms']
with_gains = saved['gains']['position_error_m']['rms']
without = saved['plain']['position_error_m']['rms']
print(f'$MECH held-out position rms: floor {floor:.3e} with --gains {with_gains:.3e} '
      f'without {without:.3e}', file=open('numbers.txt', 'w'))
assert with_gains < 1.15 * floor, (with_gains, floor)
assert without > 1.5 * floor, (without, floor)" -- cat floor.saved.json

# The identified gains: in the model file, near the truth, with standard deviations in the
# report's blocks limbK.gain / legK.gain.
if json_holds cal_gains.json "
truth = json.load(open('truth.json'))['identified']['${CHAIN}s']
cal = j['identified']['${CHAIN}s']
for k in range($N):
    near(cal[k]['gain'], truth[k]['gain'], 1e-4, f'gain {k + 1}')"; then
  pass "$MECH: identified gains near the true ones"
else fail "$MECH: identified gains near the true ones" "$(json_holds cal_gains.json "
truth = json.load(open('truth.json'))['identified']['${CHAIN}s']
cal = j['identified']['${CHAIN}s']
for k in range($N):
    near(cal[k]['gain'], truth[k]['gain'], 1e-4, f'gain {k + 1}')" 2>&1)"; fi
if json_holds report_gains.json "
blocks = {}
for stage in j['stages']:
    for part in stage['limbs']:
        for name, sd in part['std_dev'].items():
            if name.endswith('.gain'):
                assert name == f\"${CHAIN}{part['limb']}.gain\", name
                assert len(sd) == 1 and 0 < sd[0] < 1e-4, (name, sd)
                blocks[name] = sd
assert sorted(blocks) == sorted(f'${CHAIN}{k}.gain' for k in range(1, $N + 1)), blocks"; then
  pass "$MECH: the report has every gain's standard deviation"
else fail "$MECH: the report has every gain's standard deviation" "see report_gains.json"; fi
if ! grep -q '\.gain' report_plain.json && ! grep -q '"gain"' cal_plain.json; then
  pass "$MECH: without --gains no gain is identified or written"
else fail "$MECH: without --gains no gain is identified or written" "gain keys found"; fi

# Known gains are kept and used: starting from the truth (gains included) without --gains.
expect_ok "$MECH: calibrate from a model with gains" -- "$P" calibrate "${PLUGIN[@]}" \
  --model truth.json --data id.csv --refine --out cal_known.json
if json_holds cal_known.json "
truth = json.load(open('truth.json'))['identified']['${CHAIN}s']
assert [l['gain'] for l in j['identified']['${CHAIN}s']] == [l['gain'] for l in truth]"; then
  pass "$MECH: gains not identified stay as the model gives them"
else fail "$MECH: gains not identified stay as the model gives them" "gains changed"; fi
expect_json "$MECH: ... and are used (floor reached)" "
floor = saved['floor']['position_error_m']['rms']
assert j['position_error_m']['rms'] < 1.15 * floor, (j['position_error_m']['rms'], floor)" -- \
  "$P" validate "${PLUGIN[@]}" --model cal_known.json --data val.csv --json

# The identified model with gains answers fk (the round trip itself: actuator_gains_test.cpp).
q=$(py -c "print(','.join(str(0.01 * (k % 3 - 1)) for k in range($N)))")
expect_json "$MECH: fk (identified with gains)" "assert j['converged']" -- \
  "$P" fk "${PLUGIN[@]}" --model cal_gains.json --q "$q" --json

# Data that cannot determine a gain: input 1 the same in every row.
py - id.csv >const.csv <<'PYTHON'
import sys
lines = open(sys.argv[1]).read().splitlines()
header = None
for line in lines:
    if line.startswith('#') or not line.strip():
        print(line); continue
    if header is None:
        header = line.split(','); print(line); continue
    f = line.split(','); f[header.index('q1')] = '0.01'; print(','.join(f))
PYTHON
expect_fail 1 "$MECH: --gains refuses an actuator that never moves" "actuator 1" "${CHAIN}1\.gain" -- \
  "$P" calibrate "${PLUGIN[@]}" --model m.json --data const.csv --gains --out bad.json
[ ! -e bad.json ] || fail "$MECH: no output on refusal" "bad.json written"

# An explicit nominal geometry (the built-in mechanisms): the truth's limbs as the nominal
# (gains included) is the truth; with a symmetric parameter as well it is refused, naming the key.
if [ ${#PLUGIN[@]} -eq 0 ]; then
py - truth.json "$SYMMETRIC" <<'PYTHON'
import json, sys
t = json.load(open(sys.argv[1]))
explicit = {"mechanism": t["mechanism"], "nominal": t["identified"]}
json.dump(explicit, open("explicit.json", "w"), indent=1)
explicit["nominal"] = dict(t["identified"], **{sys.argv[2]: 0.3})
json.dump(explicit, open("both.json", "w"), indent=1)
PYTHON
expect_json "$MECH: an explicit nominal with gains is the machine it describes" "
floor = saved['floor']['position_error_m']['rms']
near(j['position_error_m']['rms'], floor, 1e-12, 'explicit nominal rms')" -- \
  "$P" validate "${PLUGIN[@]}" --model explicit.json --data val.csv --json
expect_fail 1 "$MECH: nominal given twice is refused naming the key" "both\.json" \
  "nominal\.$SYMMETRIC" "${CHAIN}s" -- "$P" validate "${PLUGIN[@]}" --model both.json --data val.csv
fi

# Usage errors name the option.
for bad in -0.1 nan; do
  expect_fail 2 "$MECH: --perturb-gains $bad is a usage error" "--perturb-gains" -- \
    "$P" simulate "${PLUGIN[@]}" --model m.json --perturb-gains "$bad" --out x.csv
done
cat numbers.txt
finish
