#!/usr/bin/env bash
# `calibrate --robust` and `--loss NAME --loss-scale S` (docs/robust.md) on simulated machines
# with known truth and known planted blunders, for the 3-PRS and the 3-RPS:
#
#   bash tests/cli/robust_test.sh PATH_TO_PKMCAL [PLUGIN_6PUS.so]
#
# Each machine: ~1 mm manufacturing errors, 5 um tracker noise, points form, 108 identify rows
# and the other 108 configurations of the same grid without noise as the held-out truth. Four
# identify rows get one reflector coordinate 2 mm off. --robust must name exactly those four
# (id and file line) and come within 10 % of a calibration on the 104 clean rows (held-out
# position error); on the clean file it may flag at most 2 rows and must stay within 5 % of the
# plain result. --loss cauchy with gauss-newton, levenberg-marquardt and nlopt:LD_LBFGS names the
# same four rows (weight below 0.1). Bad options are usage errors (exit 2) with one line. With
# the test plugin's 6-PUS (tests/plugins/test_plugin_6pus.cpp), --robust and --loss must find
# the planted rows in a mechanism the framework knows only through the plugin interface.

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$HERE/lib.sh"
if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL [PLUGIN_6PUS.so]" >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
PLUGIN=${2:+$(absolute "$2")}
test_setup robust
cd "$WORK"

# rms_error MODEL DATA: the held-out position error (rms, m) of MODEL on DATA.
rms_error() {
  "$PKMCAL" validate --model "$1" --data "$2" --json >"$WORK/v.json"
  py -c 'import json,sys; print(json.load(open(sys.argv[1]))["position_error_m"]["rms"])' "$WORK/v.json"
}

# plant IN OUT: OUT is IN with one reflector coordinate 2 mm off in four rows (data rows 6, 31,
# 62, 100: a platform and a base reflector among them); prints the planted rows as
# "id:line" words, the line counted in the file (comments and header included).
plant() {
  py - "$1" "$2" <<'PYTHON'
import sys
src, dst = sys.argv[1], sys.argv[2]
lines = open(src).read().split("\n")
planted = {5: "m1x", 30: "m2z", 61: "n1y", 99: "m3y"}
header, row, out = None, -1, []
for number, line in enumerate(lines, start=1):
    text = line.strip()
    if not text or text.startswith("#"):
        out.append(line); continue
    if header is None:
        header = text.split(","); out.append(line); continue
    row += 1
    fields = line.split(",")
    if row in planted:
        k = header.index(planted[row])
        fields[k] = repr(float(fields[k]) + 2e-3)
        print(f"{fields[header.index('id')]}:{number}", end=" ")
    out.append(",".join(fields))
open(dst, "w").write("\n".join(out))
PYTHON
}

# drop_rows IN OUT: IN without the planted rows (by data-row index, as plant alters them).
drop_rows() {
  py - "$1" "$2" <<'PYTHON'
import sys
src, dst = sys.argv[1], sys.argv[2]
header, row, out = None, -1, []
for line in open(src).read().split("\n"):
    text = line.strip()
    if not text or text.startswith("#"):
        out.append(line); continue
    if header is None:
        header = text; out.append(line); continue
    row += 1
    if row not in (5, 30, 61, 99):
        out.append(line)
open(dst, "w").write("\n".join(out))
PYTHON
}

# outliers_are REPORT "id:line ..." MAXCOUNT USED: the report's outliers are exactly these rows
# (MAXCOUNT empty), or at most MAXCOUNT rows (the words empty); rows_used is USED (a python
# expression that may use `got`, the outliers as "id:line").
outliers_are() {
  json_holds "$1" "
want = '''$2'''.split()
got = [f\"{o['id']}:{o['line']}\" for o in j['outliers']]
assert all(isinstance(o['id'], str) and isinstance(o['line'], int) for o in j['outliers']), j['outliers']
assert all(o['residual_m'] > 0 and o['limb'] >= 1 and o['stage'] for o in j['outliers']), j['outliers']
if '$3':
    assert len(got) <= int('$3'), f'{len(got)} outliers on clean data: {got}'
else:
    assert got == want, f'outliers {got}, planted {want}'
assert j['rows_used'] == $4, f\"rows_used {j['rows_used']}, expected $4\"
"
}

# within ACTUAL REFERENCE FRACTION: ACTUAL <= (1 + FRACTION) REFERENCE.
within() { py -c 'import sys; a, r, f = map(float, sys.argv[1:]); sys.exit(0 if a <= (1 + f) * r else 1)' "$@"; }

for MECH in 3-PRS 3-RPS; do
  m=${MECH,,}
  "$PKMCAL" init "$MECH" --out "$m-nominal.json" >/dev/null
  common=(--model "$m-nominal.json" --perturb 1e-3 --grid 6 --seed 31)
  "$PKMCAL" simulate "${common[@]}" --noise 5e-6 --form points --out "$m-id.csv" \
    --split-out "$m-val-noisy.csv" >/dev/null 2>&1
  "$PKMCAL" simulate "${common[@]}" --noise 0 --out "$m-id-truth.csv" \
    --split-out "$m-val.csv" >/dev/null 2>&1
  planted=$(plant "$m-id.csv" "$m-blunders.csv")
  drop_rows "$m-id.csv" "$m-clean104.csv"
  rows=$(awk -F, '!/^[ \t]*(#|$)/ { n++ } END { print n - 1 }' "$m-id.csv")
  [ "$rows" -eq 108 ] || { fail "$m: 108 identify rows" "$rows"; continue; }

  cal() { "$PKMCAL" calibrate --model "$m-nominal.json" "$@" >/dev/null; }
  cal --data "$m-clean104.csv" --out "$m-cal104.json"
  e104=$(rms_error "$m-cal104.json" "$m-val.csv")
  cal --data "$m-id.csv" --out "$m-plain.json"
  eplain=$(rms_error "$m-plain.json" "$m-val.csv")
  cal --data "$m-blunders.csv" --out "$m-plain-blunders.json"
  eblunder=$(rms_error "$m-plain-blunders.json" "$m-val.csv")
  # The blunders matter: a plain fit on them is far off (else the test below proves nothing).
  if within "$eblunder" "$e104" 1.0; then
    fail "$m: blunders spoil a plain fit" "error $eblunder vs $e104 on the clean rows"
  else
    pass "$m: blunders spoil a plain fit ($eblunder m vs $e104 m)"
  fi

  run "$PKMCAL" calibrate --model "$m-nominal.json" --data "$m-blunders.csv" --out "$m-rob.json" \
    --report "$m-rob-report.json" --robust
  if [ "$STATUS" -ne 0 ]; then
    fail "$m: --robust on blunders" "exit $STATUS: $(stderr_text)"
  else
    if why=$(outliers_are "$m-rob-report.json" "$planted" "" 104); then
      pass "$m: --robust names the planted rows ($planted)"
    else
      fail "$m: --robust names the planted rows" "$why"
    fi
    # One stderr line naming them.
    lines=$(line_count "$ERR")
    first=${planted%%:*}
    if [ "$lines" -eq 1 ] && grep -q "4 of 108 rows are outliers" "$ERR" && grep -q "'$first'" "$ERR"; then
      pass "$m: --robust says so on one stderr line"
    else
      fail "$m: --robust says so on one stderr line" "$(stderr_text)"
    fi
    erob=$(rms_error "$m-rob.json" "$m-val.csv")
    if within "$erob" "$e104" 0.10; then
      pass "$m: --robust within 10 % of the 104 clean rows ($erob m vs $e104 m)"
    else
      fail "$m: --robust within 10 % of the 104 clean rows" "$erob m vs $e104 m"
    fi
  fi

  run "$PKMCAL" calibrate --model "$m-nominal.json" --data "$m-id.csv" --out "$m-rob-clean.json" \
    --report "$m-rob-clean-report.json" --robust
  if [ "$STATUS" -ne 0 ]; then
    fail "$m: --robust on clean data" "exit $STATUS: $(stderr_text)"
  else
    if why=$(outliers_are "$m-rob-clean-report.json" "" 2 "108 - len(got)"); then
      pass "$m: --robust flags at most 2 clean rows"
    else
      fail "$m: --robust flags at most 2 clean rows" "$why"
    fi
    eclean=$(rms_error "$m-rob-clean.json" "$m-val.csv")
    if within "$eclean" "$eplain" 0.05; then
      pass "$m: --robust on clean data within 5 % of plain ($eclean m vs $eplain m)"
    else
      fail "$m: --robust on clean data within 5 % of plain" "$eclean m vs $eplain m"
    fi
  fi

  [ "$MECH" = 3-PRS ] || continue
  for OPT in gauss-newton levenberg-marquardt nlopt:LD_LBFGS; do
    run "$PKMCAL" calibrate --model "$m-nominal.json" --data "$m-blunders.csv" \
      --out "$m-loss.json" --report "$m-loss-report.json" --loss cauchy --loss-scale 2e-5 \
      --optimizer "$OPT"
    if [ "$STATUS" -ne 0 ]; then
      fail "$m: --loss cauchy with $OPT" "exit $STATUS: $(stderr_text)"
      continue
    fi
    if why=$(outliers_are "$m-loss-report.json" "$planted" "" 108); then
      pass "$m: --loss cauchy with $OPT names the planted rows"
    else
      fail "$m: --loss cauchy with $OPT names the planted rows" "$why"
    fi
    eloss=$(rms_error "$m-loss.json" "$m-val.csv")
    if within "$eloss" "$e104" 0.5; then
      pass "$m: --loss cauchy with $OPT within 50 % of the 104 clean rows ($eloss m vs $e104 m)"
    else
      fail "$m: --loss cauchy with $OPT within 50 % of the 104 clean rows" "$eloss m vs $e104 m"
    fi
  done
done

# A plugin mechanism: the screening and the losses are the framework's, not the mechanism's.
if [ -n "$PLUGIN" ]; then
  pl=(--plugin "$PLUGIN")
  "$PKMCAL" init 6-PUS "${pl[@]}" --out pus-nominal.json >/dev/null
  "$PKMCAL" simulate "${pl[@]}" --model pus-nominal.json --perturb 1e-3 --grid 3 --seed 4 \
    --noise 5e-6 --form points --out pus-id.csv >/dev/null 2>&1
  planted=$(plant pus-id.csv pus-blunders.csv)
  for how in "--robust" "--loss huber --loss-scale 2e-5"; do
    # shellcheck disable=SC2086
    run "$PKMCAL" calibrate "${pl[@]}" --model pus-nominal.json --data pus-blunders.csv \
      --out pus-cal.json --report pus-report.json $how
    used=$([ "$how" = --robust ] && echo 725 || echo 729)
    if [ "$STATUS" -ne 0 ]; then
      fail "6-PUS plugin: $how" "exit $STATUS: $(stderr_text)"
    elif why=$(outliers_are pus-report.json "$planted" "" "$used"); then
      pass "6-PUS plugin: $how names the planted rows"
    else
      fail "6-PUS plugin: $how names the planted rows" "$why"
    fi
  done
fi

# Bad options: usage errors (exit 2), one line, nothing written.
base=(calibrate --model 3-prs-nominal.json --data 3-prs-id.csv --out bad.json)
expect_fail 2 "unknown loss lists the valid ones" "unknown loss 'lorentz'" "huber" "cauchy" -- \
  "$PKMCAL" "${base[@]}" --loss lorentz --loss-scale 1e-5
expect_fail 2 "--loss without --loss-scale" "needs --loss-scale" -- \
  "$PKMCAL" "${base[@]}" --loss huber
expect_fail 2 "--loss-scale without --loss" "needs --loss" -- \
  "$PKMCAL" "${base[@]}" --loss-scale 1e-5
for scale in 0 -1e-5 inf nan 1e400 abc 1e-5m; do
  expect_fail 2 "--loss-scale $scale" "--loss-scale" "finite number > 0" -- \
    "$PKMCAL" "${base[@]}" --loss huber --loss-scale "$scale"
done
expect_fail 2 "--robust with --loss" "exclude each other" -- \
  "$PKMCAL" "${base[@]}" --robust --loss huber --loss-scale 1e-5
if [ -e bad.json ]; then fail "no output after a usage error" "bad.json exists"; else pass "no output after a usage error"; fi

finish
