#!/usr/bin/env bash
# The conformance kit through the command line: `pkmcal check-plugin MECHANISM [--model M.json]
# [--json]` passes every built-in and the out-of-tree 6-PUS, and names the failing check of
# each faulty mechanism of tests/plugins/test_plugin_faults.cpp (exit 1, one line on stderr);
# `plugins` shows the declared degrees of freedom beside the Gruebler count and the reason
# where they differ; a degenerate calibration says whether the fault is structural or the
# data's; the linear delta's calibration says what it keeps (the platform joints e).
#
#   check_plugin_test.sh PKMCAL TEST_PLUGIN_DIR SECTION   (builtins, plugins, faults, notes)
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
P=$(absolute "$1")
PLUGINS=$(cd "$2" && pwd)
SECTION=$3
FAULTS=$PLUGINS/pkmcal_test_plugin_faults.so
PUS=$PLUGINS/pkmcal_test_plugin_6pus.so
test_setup "check-plugin-$SECTION"
cd "$WORK"

# A passing run: exit 0, every check PASS or SKIP (none FAIL), "all 8 checks pass", nothing on
# stderr.
expect_pass() {
  local name=$1
  shift 2
  run "$@"
  local problems=""
  [ "$STATUS" -eq 0 ] || problems+="exit $STATUS; "
  [ "$(grep -Ec '^(PASS|SKIP) ' "$OUT")" -eq 8 ] || problems+="not 8 PASS (or SKIP) lines; "
  grep -q '^FAIL ' "$OUT" && problems+="a FAIL line; "
  grep -q '^all 8 checks pass' "$OUT" || problems+="no summary line; "
  [ -s "$ERR" ] && problems+="stderr: $(stderr_text); "
  if [ -z "$problems" ]; then pass "$name"; else fail "$name" "$problems$(head -c 600 "$OUT")"; fi
}

# A failing run: exit 1, a FAIL line for CHECK on stdout, one stderr line naming it.
expect_check_fails() {
  local name=$1 check=$2
  shift 3
  run "$@"
  local problems=""
  [ "$STATUS" -eq 1 ] || problems+="exit $STATUS, expected 1; "
  grep -q "^FAIL $check " "$OUT" || problems+="no FAIL $check line; "
  [ "$(line_count "$ERR")" -eq 1 ] || problems+="$(line_count "$ERR") stderr lines; "
  grep -Eq "check-plugin .*fail: .*$check" "$ERR" || problems+="stderr does not name $check; "
  if [ -z "$problems" ]; then pass "$name"; else
    fail "$name" "$problems$(stderr_text) $(head -c 600 "$OUT")"; fi
}

case $SECTION in
builtins)
  for mech in 3-PRS 3-RPS 6-UPS linear-delta rotary-delta orthoglide; do
    expect_pass "check-plugin $mech: every check passes" -- "$P" check-plugin "$mech"
  done
  # --json: the same verdict, one object; every check's worst within its tolerance.
  expect_json "check-plugin 3-PRS --json" "
assert j['mechanism'] == '3-PRS' and j['source'] == 'built-in', j
assert j['passed'] is True and j['failed'] == [], j['failed']
names = [c['name'] for c in j['checks']]
assert names == ['closure-jacobian-pose', 'closure-jacobian-parameters', 'ik-fk', 'fk-ik',
                 'model-read-back', 're-expression', 'perturbation', 'identifiability'], names
for c in j['checks']:
    assert c['passed'] and not c['skipped'], c
    assert c['worst'] <= c['tolerance'], c" -- "$P" check-plugin 3-PRS --json
  # --model: a perturbed machine's model file passes too.
  run "$P" init 3-RPS --out rps.json
  run "$P" simulate --model rps.json --perturb 1e-3 --seed 3 --grid 2 --out unused.csv \
    --truth-out rps-true.json
  expect_pass "check-plugin 3-RPS --model (a perturbed machine)" -- \
    "$P" check-plugin 3-RPS --model rps-true.json
  expect_fail 1 "check-plugin --model of another mechanism" "rps-true.json" "3-RPS" "3-PRS" -- \
    "$P" check-plugin 3-PRS --model rps-true.json
  expect_fail 2 "check-plugin of an unknown mechanism is a usage error" "no-such" -- \
    "$P" check-plugin no-such
  expect_fail 2 "check-plugin without a mechanism is a usage error" "mechanism" -- \
    "$P" check-plugin
  ;;
plugins)
  expect_pass "check-plugin 6-PUS (the out-of-tree example)" -- \
    "$P" check-plugin 6-PUS --plugin "$PUS"
  expect_pass "check-plugin pss-delta (a faithful wrapper, another topology)" -- \
    "$P" --plugin "$FAULTS" check-plugin pss-delta
  # plugins: the degrees of freedom beside the Gruebler count, and why they differ.
  run "$P" plugins --plugin "$FAULTS"
  if grep -q "degrees of freedom 3, Gruebler count 9: each S-S link spins idly" "$OUT" &&
    grep -q "degrees of freedom 3, Gruebler count 3$" "$OUT" &&
    grep -q "degrees of freedom 6, Gruebler count 6$" "$OUT"; then
    pass "plugins prints the degrees of freedom, the Gruebler count and the exception's reason"
  else fail "plugins prints the degrees of freedom and the Gruebler count" "$(head -c 900 "$OUT")"; fi
  expect_json "plugins --json: gruebler_mobility, and mobility_exception where it differs" "
by = {e['name']: e for e in j['mechanisms']}
for name, e in by.items():
    for key in ('name', 'actuators', 'source', 'independent_coordinates', 'degrees_of_freedom',
                'topology', 'gruebler_mobility'):
        assert key in e, (name, key)
# Counted by hand: 3 limbs P-S-S, 8 bodies, 9 joints: 6 (8 - 1 - 9) + 3 (1 + 3 + 3) = 9.
assert by['pss-delta']['gruebler_mobility'] == 9, by['pss-delta']
assert by['pss-delta']['degrees_of_freedom'] == 3
assert 'spins idly' in by['pss-delta']['mobility_exception']
# P-R-S x3: 8 bodies, 9 joints: 6 (8 - 1 - 9) + 3 (1 + 1 + 3) = 3. U-P-S x6: 14 bodies, 18
# joints: 6 (14 - 1 - 18) + 6 (2 + 1 + 3) = 6.
assert by['3-PRS']['gruebler_mobility'] == 3 and by['6-UPS']['gruebler_mobility'] == 6
for name in ('3-PRS', '3-RPS', '6-UPS', 'linear-delta', 'rotary-delta', 'orthoglide'):
    assert by[name]['gruebler_mobility'] == by[name]['degrees_of_freedom'], name
    assert 'mobility_exception' not in by[name], name" -- "$P" plugins --json --plugin "$FAULTS"
  ;;
faults)
  expect_check_fails "faulty-jacobian: the Jacobian check fails" closure-jacobian-pose -- \
    "$P" check-plugin faulty-jacobian --plugin "$FAULTS"
  grep -q "^PASS ik-fk " "$OUT" && pass "faulty-jacobian: ik-fk still passes" ||
    fail "faulty-jacobian: ik-fk still passes" "$(head -c 600 "$OUT")"
  expect_check_fails "faulty-ik: ik-fk fails" ik-fk -- \
    "$P" check-plugin faulty-ik --plugin "$FAULTS"
  grep -q "^FAIL fk-ik " "$OUT" && pass "faulty-ik: fk-ik fails too" ||
    fail "faulty-ik: fk-ik fails too" "$(head -c 600 "$OUT")"
  expect_check_fails "faulty-plan: identifiability fails, structurally" identifiability -- \
    "$P" check-plugin faulty-plan --plugin "$FAULTS"
  grep -q "^FAIL identifiability .*structural.*offset_a" "$OUT" &&
    pass "faulty-plan: the failure names the offsets" ||
    fail "faulty-plan: the failure names the offsets" "$(head -c 900 "$OUT")"
  # --json of a failure: still one object on stdout, exit 1.
  run "$P" check-plugin faulty-ik --json --plugin "$FAULTS"
  if [ "$STATUS" -eq 1 ] && message=$(json_holds "$OUT" "
assert j['passed'] is False and j['failed'] == ['ik-fk', 'fk-ik'], j['failed']
ik = [c for c in j['checks'] if c['name'] == 'ik-fk'][0]
near(ik['worst'], 1e-4, 1e-9, 'the injected IK error')"); then
    pass "faulty-ik --json: passed false, failed [ik-fk, fk-ik], worst = the injected 1e-4"
  else fail "faulty-ik --json" "exit $STATUS; ${message:-}"; fi
  ;;
notes)
  # Degenerate data: the data's fault (one configuration measured 12 times) or the plan's
  # (faulty-plan: offsets that only appear as their sum).
  run "$P" init 3-PRS --out prs.json
  py - <<'PYTHON'
with open("repeated.csv", "w") as f:
    f.write("id,q1,q2,q3\n")
    for k in range(12):
        f.write(f"c{k},0.01,-0.02,0.03\n")
PYTHON
  run "$P" simulate --model prs.json --inputs repeated.csv --perturb 1e-3 --noise 5e-6 \
    --out repeated-data.csv
  expect_fail 1 "calibrate on one configuration repeated: the data's fault" \
    "do not determine" "\(the data's: on exact data from a full grid" "!structural" -- \
    "$P" calibrate --model prs.json --data repeated-data.csv --out cal.json
  run "$P" init faulty-plan --out faulty.json --plugin "$FAULTS"
  run "$P" simulate --model faulty.json --grid 4 --noise 5e-6 --out good.csv --plugin "$FAULTS"
  expect_fail 1 "calibrate with offsets that never appear apart: structural" \
    "offset_a" "\(structural: .*never appear apart" "!the data's" -- \
    "$P" calibrate --model faulty.json --data good.csv --out cal.json --plugin "$FAULTS"
  # The linear delta keeps its platform joints e, and says so in the table and the report.
  run "$P" init linear-delta --out delta.json
  run "$P" simulate --model delta.json --grid 4 --perturb 1e-3 --noise 5e-6 --out delta.csv
  run "$P" calibrate --model delta.json --data delta.csv --out delta-cal.json \
    --report delta-report.json
  if [ "$STATUS" -eq 0 ] &&
    grep -q "^not identified, kept at the model's values .*: limb1.e, limb2.e, limb3.e$" "$OUT"
  then pass "calibrate linear-delta: the table says e is kept"
  else fail "calibrate linear-delta: the table says e is kept" "$(stderr_text) $(cat "$OUT")"; fi
  if message=$(json_holds delta-report.json "
assert j['not_identified'] == ['limb1.e', 'limb2.e', 'limb3.e'], j['not_identified']"); then
    pass "calibrate linear-delta --report: not_identified lists e"
  else fail "calibrate linear-delta --report: not_identified lists e" "$message"; fi
  # ... and kept it is: calibrated on other data (another seed), e is the same to the digit,
  # while the base-side points moved.
  run "$P" simulate --model delta.json --grid 4 --perturb 1e-3 --noise 5e-6 --seed 2 \
    --out delta2.csv
  run "$P" calibrate --model delta.json --data delta2.csv --out delta-cal2.json
  if message=$(py - <<'PYTHON' 2>&1
import json
a = json.load(open("delta-cal.json"))["identified"]["limbs"]
b = json.load(open("delta-cal2.json"))["identified"]["limbs"]
for la, lb in zip(a, b):
    assert la["e"] == lb["e"], (la["e"], lb["e"])
    assert max(abs(x - y) for x, y in zip(la["C"], lb["C"])) > 1e-5, (la["C"], lb["C"])
PYTHON
  ); then pass "calibrate linear-delta: e is the model's on two data sets, C is not"
  else fail "calibrate linear-delta: e is the model's on two data sets, C is not" "$message"; fi
  run "$P" simulate --model prs.json --grid 4 --perturb 1e-3 --noise 5e-6 --out prs.csv
  run "$P" calibrate --model prs.json --data prs.csv --out prs-cal.json --report prs-report.json
  if [ "$STATUS" -eq 0 ] && ! grep -q "not identified" "$OUT" &&
    json_holds prs-report.json "assert j['not_identified'] == []" >/dev/null; then
    pass "calibrate 3-PRS: nothing kept, nothing said"
  else fail "calibrate 3-PRS: nothing kept, nothing said" "$(stderr_text) $(cat "$OUT")"; fi
  ;;
*)
  echo "unknown section $SECTION" >&2
  exit 2
  ;;
esac
finish
