#!/usr/bin/env bash
# Hostile inputs on the pkmcal command line: calibrations that do not reach a solution, bad
# numbers, --threads out of range, plugins that throw what is no std::exception, absurd rows.
#
#   bash tests/cli/calibrate_failure_test.sh PATH_TO_PKMCAL DATA_DIR TEST_PLUGIN_DIR
#
# DATA_DIR is examples/data (nominal.json, truth-model.json, identify.csv, validate.csv of a
# 3-PRS); TEST_PLUGIN_DIR holds the test plugins (pkmcal_test_plugin_throw_int.so). Every input
# is made from those in a temporary folder, removed on exit. Prints "PASS name" or
# "FAIL name: details" per check and ends with "N passed, M failed"; exits 0 iff all passed.
#
# Expected values come from the inputs, never from pkmcal's own output: line numbers from the
# files the script writes, error floors from validating the true machine (truth-model.json) on
# the same rows, the geometry of a rigid shift (moving every measured pose by 1 m in z is a
# translation of the tracker's frame, which the calibration's frames absorb: the errors must be
# those of the unshifted data).

set -euo pipefail

if [ $# -ne 3 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL DATA_DIR TEST_PLUGIN_DIR" >&2
  exit 2
fi
PKMCAL=$1
DATA=$2
PLUGINS=$3
[ -x "$PKMCAL" ] || { echo "$0: $PKMCAL is not an executable" >&2; exit 2; }
for f in nominal.json truth-model.json identify.csv validate.csv; do
  [ -r "$DATA/$f" ] || { echo "$0: $DATA/$f is missing" >&2; exit 2; }
done
THROWER=$PLUGINS/pkmcal_test_plugin_throw_int.so
[ -r "$THROWER" ] || { echo "$0: $THROWER is missing" >&2; exit 2; }
# Its absolute path: what the messages of a loaded plugin's code name (MechanismType::source).
THROWER=$(cd "$(dirname "$THROWER")" && pwd)/$(basename "$THROWER")
command -v python3 >/dev/null || { echo "$0: python3 is needed" >&2; exit 2; }

WORK=$(mktemp -d -t pkmcal-calfail.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
OUT=$WORK/stdout
ERR=$WORK/stderr
NOMINAL=$DATA/nominal.json
TRUTH=$DATA/truth-model.json
unset PKMCAL_PLUGIN_PATH PKMCAL_TEST_THROW

passed=0
failed=0
pass() { echo "PASS $1"; passed=$((passed + 1)); }
fail() { echo "FAIL $1: $2"; failed=$((failed + 1)); }
stderr_text() { tr '\n' '|' <"$ERR" | cut -c1-600; }

# run COMMAND...: stdout in $OUT, stderr in $ERR, exit status in $STATUS (never stops the script).
run() {
  STATUS=0
  "$@" >"$OUT" 2>"$ERR" || STATUS=$?
}

# A regular expression (ERE) matching the text literally.
re() { printf '%s' "$1" | sed 's/[][\.*^$+?(){}|]/\\&/g'; }

# expect_fail STATUS NAME PATTERN... -- COMMAND...: the command exits with STATUS, prints nothing
# on stdout and exactly one line on stderr matching every PATTERN ("!RE": must not match).
expect_fail() {
  local want=$1 name=$2
  shift 2
  local patterns=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do
    patterns+=("$1")
    shift
  done
  shift
  run "$@"
  local problems="" lines p
  [ "$STATUS" -eq "$want" ] || problems+="exit status $STATUS, expected $want; "
  lines=$(awk 'END { print NR }' "$ERR")
  [ "$lines" -eq 1 ] || problems+="$lines lines on stderr, expected 1; "
  [ -s "$OUT" ] && problems+="stdout is not empty; "
  for p in "${patterns[@]}"; do
    if [ "${p:0:1}" = "!" ]; then
      grep -Eq -- "${p:1}" "$ERR" && problems+="stderr matches /${p:1}/; "
    else
      grep -Eq -- "$p" "$ERR" || problems+="stderr does not match /$p/; "
    fi
  done
  if [ -z "$problems" ]; then pass "$name"; else fail "$name" "${problems}stderr: $(stderr_text)"; fi
}

# expect_ok NAME -- COMMAND...: exit status 0.
expect_ok() {
  local name=$1
  shift 2
  run "$@"
  if [ "$STATUS" -eq 0 ]; then pass "$name"; else
    fail "$name" "exit status $STATUS, expected 0; stderr: $(stderr_text)"
  fi
}

# expect_absent NAME FILE...: none of the files exists.
expect_absent() {
  local name=$1 f present=""
  shift
  for f in "$@"; do [ -e "$f" ] && present+="$f "; done
  if [ -z "$present" ]; then pass "$name"; else fail "$name" "written: $present"; fi
}

# edit_rows IN OUT PYTHON: OUT is IN (a pose-form CSV) with PYTHON run on each data row as
# `row` (a dict of strings by column) with its 1-based data index `k`; comments kept.
edit_rows() {
  python3 - "$1" "$2" "$3" <<'PYTHON'
import sys
src, dst, code = sys.argv[1:4]
lines = open(src).read().splitlines()
out, header, k = [], None, 0
for line in lines:
    if line.startswith('#') or not line.strip():
        out.append(line)
        continue
    if header is None:
        header = line.split(',')
        out.append(line)
        continue
    k += 1
    row = dict(zip(header, line.split(',')))
    exec(code, {}, {'row': row, 'k': k})
    out.append(','.join(row[h] for h in header))
open(dst, 'w').write('\n'.join(out) + '\n')
PYTHON
}

# line_of FILE ID: the file line (1-based) of the row with that id.
line_of() { awk -F, -v id="$2" '$1 == id { print NR; exit }' "$1"; }

# mean_position FILE: the mean position error of `validate --json` output ("nan" if none).
mean_position() {
  python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["position_error_m"]["mean"])' \
    "$1" 2>/dev/null || echo nan
}

# ratio_at_most A B LIMIT: A / B <= LIMIT.
ratio_at_most() { python3 -c 'import sys; a,b,l=map(float,sys.argv[1:4]); sys.exit(0 if a <= l*b else 1)' "$1" "$2" "$3"; }

ID=$DATA/identify.csv
VAL=$DATA/validate.csv

# ---------------------------------------------------------------------------------------------
# 1. A calibration that does not reach a solution is a failure, unless the user keeps it.

# One row 1000 m away in x: the data's fault. Refused before anything is solved, naming the row.
F=$WORK/x1000.csv
edit_rows "$ID" "$F" "if row['id'] == 'n003': row['x'] = '1000'"
L=$(line_of "$F" n003)
expect_fail 1 "calibrate: a row at x = 1000 m is refused naming its line and id, and the stage" \
  "^pkmcal: error: $(re "$F"):$L: row 'n003'" "stage '[a-z-]+', limb [1-3]" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/x1000.json" \
  --report "$WORK/x1000.report.json"
expect_absent "calibrate: nothing written for the x = 1000 m row" "$WORK/x1000.json" \
  "$WORK/x1000.report.json"

# One row 2 m away in x (inside the start check's bound, a thousand machine sizes): the fit
# of a planar linkage cannot settle (no geometry of the limb puts that row within 2 m of the
# others' fit). Refused at that stage and limb; --keep-unconverged writes the model anyway, and
# warns that it assembles none of the rows (its first row named).
F=$WORK/x2.csv
edit_rows "$ID" "$F" "if row['id'] == 'n003': row['x'] = str(float(row['x']) + 2.0)"
FIRST=$(awk -F, '!/^#/ && $1 != "id" { print $1; exit }' "$F")
L=$(line_of "$F" "$FIRST")
expect_fail 1 "calibrate: a sub-problem stopped at max-iterations is a failure naming stage and limb" \
  "^pkmcal: error: stage 'planar-linkages', limb [1-3]: gauss-newton did not converge \(max-iterations" \
  "keep-unconverged" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/x2.json" --report "$WORK/x2.r.json"
expect_absent "calibrate: nothing written for the unconverged calibration" "$WORK/x2.json" \
  "$WORK/x2.r.json"
expect_fail 1 "calibrate --seed-only: the same, at the same stage (no later stage blames the data)" \
  "^pkmcal: error: stage 'planar-linkages', limb [1-3]: gauss-newton did not converge" \
  "!do not determine" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/x2.json" --seed-only
# --seed-only: with the whole plan the refinement stage, started from the unconverged linkage,
# refuses its data (the linkage parameters undetermined there), exit 1, naming that stage.
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/x2.json" --keep-unconverged \
  --seed-only
if [ "$STATUS" -eq 0 ] && [ -s "$WORK/x2.json" ] &&
  grep -q "^pkmcal: warning: stage 'planar-linkages', limb [1-3]: .*kept$" "$ERR" &&
  grep -q "^pkmcal: warning: the identified model fails forward kinematics on .*$(re "$F"):$L: row '$FIRST'" "$ERR"; then
  pass "calibrate --keep-unconverged: writes the model, exit 0, the faults as warnings"
else
  fail "calibrate --keep-unconverged" "exit $STATUS; stderr: $(stderr_text)"
fi

# Every measured pose 1 m higher: a translation of the tracker's frame. Gauss-Newton (the
# default) must converge from that far start to the noise floor, as on the unshifted data.
SHIFTED=$WORK/z1.csv
SHIFTED_VAL=$WORK/z1_validate.csv
edit_rows "$ID" "$SHIFTED" "row['z'] = repr(float(row['z']) + 1.0)"
edit_rows "$VAL" "$SHIFTED_VAL" "row['z'] = repr(float(row['z']) + 1.0)"
run "$PKMCAL" validate --model "$TRUTH" --data "$VAL" --json
[ "$STATUS" -eq 0 ] || { fail "validate the true machine" "exit $STATUS: $(stderr_text)"; }
FLOOR=$(mean_position "$OUT")
for plan in "" "--seed-only"; do
  for optimizer in gauss-newton; do
    name="calibrate $plan --optimizer $optimizer on data 1 m off in z"
    model=$WORK/z1_${optimizer}${plan}.json
    run "$PKMCAL" calibrate --model "$NOMINAL" --data "$SHIFTED" --out "$model" \
      --optimizer "$optimizer" $plan
    if [ "$STATUS" -ne 0 ]; then
      fail "$name: exit 0" "exit $STATUS; stderr: $(stderr_text)"
      continue
    fi
    pass "$name: exit 0"
    run "$PKMCAL" validate --model "$model" --data "$SHIFTED_VAL" --json
    mean=$(mean_position "$OUT")
    # The bounds of tests/plugins/mechanism_workflow_test.sh: 1.5x the floor with the whole
    # plan (the default), 2.5x for the two steps alone (--seed-only).
    limit=1.5
    [ -n "$plan" ] && limit=2.5
    if [ "$STATUS" -eq 0 ] && ratio_at_most "$mean" "$FLOOR" "$limit"; then
      pass "$name: held-out mean position error $mean <= ${limit}x the floor $FLOOR"
    else
      fail "$name: held-out error" "mean $mean m, floor $FLOOR m (limit ${limit}x), exit $STATUS"
    fi
  done
done

# ---------------------------------------------------------------------------------------------
# 12. Non-finite and absurd residuals name the row, and no message names an empty list.

F=$WORK/x1e300.csv
edit_rows "$ID" "$F" "if row['id'] == 'n005': row['x'] = '1e300'"
L=$(line_of "$F" n005)
expect_fail 1 "calibrate: a 1e300 value names its row's line and id and the stage and limb" \
  "^pkmcal: error: $(re "$F"):$L: row 'n005'" "stage '[a-z-]+', limb [1-3]" "!\(\)" \
  "!do not determine" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/x1e300.json"
expect_absent "calibrate: nothing written for the 1e300 row" "$WORK/x1e300.json"
F=$WORK/z1e200.csv
edit_rows "$ID" "$F" "if k == 10: row['z'] = '-1e200'"
TENTH=$(awk -F, '!/^#/ && $1 != "id" { n++; if (n == 10) { print $1; exit } }' "$F")
L=$(line_of "$F" "$TENTH")
expect_fail 1 "calibrate: a -1e200 z names its row ('$TENTH', line $L)" \
  "^pkmcal: error: $(re "$F"):$L: row '$TENTH'" "!\(\)" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$F" --out "$WORK/z1e200.json"

# ---------------------------------------------------------------------------------------------
# 11. Strict numbers: one sign at most, finite, the whole token; negative values refused.

F=$WORK/plus_minus.csv
edit_rows "$ID" "$F" "if row['id'] == 'n003': row['x'] = '+-0.1'"
L=$(line_of "$F" n003)
C=$(($(awk -F, -v L="$L" 'NR == L { print length($1) + length($2) + length($3) + length($4) }' "$F") + 5))
expect_fail 1 "csv: '+-0.1' is no number (line $L, column $C)" \
  "^pkmcal: error: $(re "$F"):$L:$C: column 'x': '\+-0\.1' is not a number" -- \
  "$PKMCAL" validate --model "$NOMINAL" --data "$F"
F=$WORK/plus.csv
edit_rows "$ID" "$F" "if row['id'] == 'n003': row['x'] = '+0.001'"
expect_ok "csv: one '+' is still a sign" -- "$PKMCAL" validate --model "$NOMINAL" --data "$F"

expect_fail 2 "fk --q +-0.01 is a usage error naming --q" "^pkmcal: error: --q: element 1 \('\+-0\.01'\)" -- \
  "$PKMCAL" fk --model "$NOMINAL" --q +-0.01,0,0
expect_fail 2 "fk --q -+0.01 is a usage error" "^pkmcal: error: --q: element 2" -- \
  "$PKMCAL" fk --model "$NOMINAL" --q 0,-+0.01,0
expect_ok "fk --q +0.01,-0.01,0 is read" -- "$PKMCAL" fk --model "$NOMINAL" --q +0.01,-0.01,0
expect_fail 2 "ik --pose with +-0 is a usage error naming --pose" "^pkmcal: error: --pose: element 3" -- \
  "$PKMCAL" ik --model "$NOMINAL" --pose 0,0,+-0.7,1,0,0,0
expect_fail 2 "ik --abz with +-0 is a usage error naming --abz" "^pkmcal: error: --abz: element 1" -- \
  "$PKMCAL" ik --model "$NOMINAL" --abz +-0,0,0.7

for spec in "--range nan" "--range inf" "--range -0.1" "--range +-0.1" "--noise inf" \
  "--noise -1e-6" "--noise nan" "--perturb -1e-3" "--perturb 1e-3x" "--grid 3.5" "--grid -3" \
  "--seed -1" "--seed 1.5" "--seed +-1" "--seed 18446744073709551616"; do
  set -- $spec
  expect_fail 2 "simulate $spec is a usage error naming $1" "^pkmcal: error: $(re "$1"): " -- \
    "$PKMCAL" simulate --model "$NOMINAL" --out "$WORK/sim.csv" --grid 2 $spec
done
expect_absent "simulate: nothing written for a bad number" "$WORK/sim.csv"
expect_ok "simulate --seed 18446744073709551615 (2^64-1) --noise +1e-6 --range 0.05" -- \
  "$PKMCAL" simulate --model "$NOMINAL" --out "$WORK/sim.csv" --grid 2 \
  --seed 18446744073709551615 --noise +1e-6 --range 0.05
grep -q "seed 18446744073709551615" "$WORK/sim.csv" && pass "simulate: the seed is kept as given" \
  || fail "simulate: the seed" "$(head -1 "$WORK/sim.csv")"

expect_fail 2 "pkmcal --bogus names the option" "^pkmcal: error: .*--bogus" -- "$PKMCAL" --bogus
expect_fail 2 "pkmcal --bogus --other names the first" "^pkmcal: error: .*--bogus" -- \
  "$PKMCAL" --bogus --other
expect_fail 2 "pkmcal --bogus plugins names the option" "^pkmcal: error: .*--bogus" -- \
  "$PKMCAL" --bogus plugins

# ---------------------------------------------------------------------------------------------
# 5. --threads is bounded (interface.md: 1 to 256).

for n in 0 -1 257 100000 1.5; do
  expect_fail 2 "calibrate --threads $n is a usage error naming --threads" \
    "^pkmcal: error: --threads: " -- \
    "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/t.json" --threads "$n"
done
expect_absent "calibrate: nothing written for a bad --threads" "$WORK/t.json"
expect_ok "calibrate --threads 256 runs" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/t256.json" --threads 256
expect_ok "calibrate --threads 1 runs" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/t1.json" --threads 1
cmp -s "$WORK/t1.json" "$WORK/t256.json" && pass "calibrate: 256 threads give the same model" \
  || fail "calibrate --threads 256" "the model differs from --threads 1"

# ---------------------------------------------------------------------------------------------
# 7. A plugin that throws an int: exit 1, one line naming the plugin, never std::terminate.

FOLDER=$WORK/plugins
mkdir "$FOLDER"
cp "$THROWER" "$FOLDER/"
IN_FOLDER=$FOLDER/$(basename "$THROWER")
expect_ok "the throwing plugin loads when it throws nothing" -- "$PKMCAL" --plugin "$THROWER" plugins
expect_ok "init writes the throwing plugin's nominal model" -- \
  "$PKMCAL" init test-throw-int --out "$WORK/thrower.json" --plugin "$THROWER"

for at in entry register; do
  expect_fail 1 "a plugin throwing an int from its $at (--plugin)" \
    "^pkmcal: error: plugin $(re "$THROWER"): " "!terminate" -- \
    env PKMCAL_TEST_THROW=$at "$PKMCAL" --plugin "$THROWER" plugins
  for command in "plugins" "validate --model $NOMINAL --data $ID" "fk --model $NOMINAL --q 0,0,0" \
    "init 3-PRS --out $WORK/never.json"; do
    # shellcheck disable=SC2086
    expect_fail 1 "a plugin throwing an int from its $at (PKMCAL_PLUGIN_PATH): ${command%% *}" \
      "^pkmcal: error: plugin $(re "$IN_FOLDER"): " -- \
      env PKMCAL_TEST_THROW=$at PKMCAL_PLUGIN_PATH="$FOLDER" "$PKMCAL" $command
  done
done
expect_absent "init: nothing written when a plugin fails to load" "$WORK/never.json"
expect_fail 1 "a plugin throwing an int from its mechanism factory" \
  "^pkmcal: error: plugin $(re "$THROWER"): mechanism factory failed" -- \
  env PKMCAL_TEST_THROW=create "$PKMCAL" fk --model "$WORK/thrower.json" --q 0,0,0 --plugin "$THROWER"
expect_fail 1 "a plugin throwing an int from its nominal writer (init)" \
  "^pkmcal: error: plugin $(re "$THROWER"): default nominal writer failed" -- \
  env PKMCAL_TEST_THROW=nominal "$PKMCAL" init test-throw-int --out "$WORK/never2.json" \
  --plugin "$THROWER"
expect_absent "init: nothing written when the nominal writer throws" "$WORK/never2.json"
expect_fail 1 "a plugin's machine throwing an int from its closure equations (fk)" \
  "^pkmcal: error: plugin $(re "$IN_FOLDER"): EvaluateClosure failed" -- \
  env PKMCAL_TEST_THROW=closure PKMCAL_PLUGIN_PATH="$FOLDER" "$PKMCAL" fk \
  --model "$WORK/thrower.json" --q 0,0,0
expect_fail 1 "a plugin's machine throwing an int from its calibration plan" \
  "^pkmcal: error: plugin $(re "$THROWER"): MakeCalibrationPlan failed" -- \
  "$PKMCAL" calibrate --model "$WORK/thrower.json" --data "$ID" --out "$WORK/never3.json" \
  --plugin "$THROWER"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
