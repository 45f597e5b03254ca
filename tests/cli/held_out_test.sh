#!/usr/bin/env bash
# Held-out errors on the command line (interface.md section 3; docs/calibration.md):
# `validate --json --rows`, `calibrate --validate`, `calibrate --cross-validate K`, and the
# inputs files of `simulate --inputs`, which calibrate and validate refuse.
#
#   bash tests/cli/held_out_test.sh PATH_TO_PKMCAL DATA_DIR
#
# DATA_DIR: the 3-PRS example data (examples/data: nominal.json, truth-model.json,
# identify.csv, validate.csv and validate_truth.csv, the validate rows without noise).
# Expected values are computed here without pkmcal's code under test: per-row errors from the
# data files (the true machine's pose at a row's inputs is that row's noise-free pose), the
# cross-validated statistics from K calibrations this script runs on fold files it writes,
# pooled in python. Prints "PASS name" or "FAIL name: details" per check, then the tally.

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$HERE/lib.sh"

if [ $# -ne 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL DATA_DIR" >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
DATA=$(cd "$2" && pwd)
test_setup held-out
NOMINAL=$DATA/nominal.json
TRUTH=$DATA/truth-model.json
ID=$DATA/identify.csv
VAL=$DATA/validate.csv

# csv_rows FILE: the data rows of a measurement or inputs file as JSON lines of {column: text},
# with "_line" (1-based line in the file).
ROWS_PY='
import csv, json, sys
def rows(path):
    out, header = [], None
    for n, line in enumerate(open(path, newline=""), 1):
        t = line.strip()
        if not t or t.startswith("#"):
            continue
        fields = [f.strip() for f in t.split(",")]
        if header is None:
            header = fields
            continue
        r = dict(zip(header, fields))
        r["_line"] = n
        out.append(r)
    return out
'

# ---------------------------------------------------------------------------------------------
echo "# validate --json --rows"

run "$PKMCAL" validate --model "$TRUTH" --data "$VAL" --json --rows
cp "$OUT" "$WORK/truth-rows.json"
if [ "$STATUS" -ne 0 ]; then
  fail "validate --json --rows" "exit $STATUS; $(stderr_text)"
elif message=$(json_holds "$WORK/truth-rows.json" "$ROWS_PY
noisy, exact = rows('$VAL'), {r['id']: r for r in rows('$DATA/validate_truth.csv')}
assert len(j['rows']) == len(noisy) == j['poses'], (len(j['rows']), len(noisy))
def angle(a, b):  # the rotation angle between unit quaternions a and b
    dot = abs(sum(x * y for x, y in zip(a, b)))
    cross = math.sqrt(max(0.0, sum(x * x for x in a) * sum(y * y for y in b) - dot * dot))
    return 2 * math.atan2(cross, dot)
for r, m in zip(j['rows'], noisy):
    assert r['id'] == m['id'], ('order', r['id'], m['id'])
    e = exact[m['id']]
    p = math.dist([float(m[k]) for k in 'xyz'], [float(e[k]) for k in 'xyz'])
    q = angle([float(m[k]) for k in ('qw', 'qx', 'qy', 'qz')], [float(e[k]) for k in ('qw', 'qx', 'qy', 'qz')])
    near(r['position_error_m'], p, 1e-10, f\"row {m['id']}: position_error_m\")
    near(r['orientation_error_rad'], q, 1e-9, f\"row {m['id']}: orientation_error_rad\")
es = [r['position_error_m'] for r in j['rows']]
near(j['position_error_m']['mean'], sum(es) / len(es), 1e-12 * max(es), 'mean of the rows')
near(j['position_error_m']['max'], max(es), 0, 'max of the rows')
print(f\"{len(es)} rows\")" 2>&1); then
  pass "validate --json --rows: one row per data row in file order, each the distance and angle to its noise-free pose ($message)"
else
  fail "validate --json --rows: the rows against the noise-free poses" "$message"
fi
run "$PKMCAL" validate --model "$TRUTH" --data "$VAL" --json
if [ "$STATUS" -eq 0 ] && json_holds "$OUT" "assert 'rows' not in j, sorted(j)" >/dev/null 2>&1; then
  pass "validate --json without --rows: no rows key"
else
  fail "validate --json without --rows: no rows key" "exit $STATUS"
fi
expect_fail 2 "validate --rows without --json: a usage error" "--rows" -- \
  "$PKMCAL" validate --model "$TRUTH" --data "$VAL" --rows
# A row the machine cannot reach (q1 = 5 m): null errors there, the others as before.
py - "$VAL" "$WORK/far.csv" <<'PY'
import sys
lines = open(sys.argv[1]).read().splitlines(True)
out, header, n = [], None, 0
for line in lines:
    t = line.strip()
    if t and not t.startswith("#"):
        if header is None:
            header = t.split(",")
        else:
            n += 1
            if n == 3:
                f = t.split(",")
                f[header.index("q1")] = "5"
                line = ",".join(f) + "\n"
    out.append(line)
open(sys.argv[2], "w").write("".join(out))
PY
run "$PKMCAL" validate --model "$TRUTH" --data "$WORK/far.csv" --json --rows
if [ "$STATUS" -eq 0 ] && message=$(json_holds "$OUT" "
t = json.load(open('$WORK/truth-rows.json'))['rows']
assert j['fk_failures'] == 1 and len(j['rows']) == len(t), (j['fk_failures'], len(j['rows']))
for k, (r, s) in enumerate(zip(j['rows'], t)):
    assert r['id'] == s['id'], (r['id'], s['id'])
    if k == 2:
        assert r['position_error_m'] is None and r['orientation_error_rad'] is None, r
    else:
        assert r['position_error_m'] == s['position_error_m'], (k, r, s)" 2>&1); then
  pass "validate --json --rows: null errors at the row forward kinematics cannot solve"
else
  fail "validate --json --rows: null errors where FK failed" "exit $STATUS; ${message:-}; $(stderr_text)"
fi

# ---------------------------------------------------------------------------------------------
echo "# calibrate --validate"

run "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/cal.json" \
  --report "$WORK/report.json" --validate "$VAL"
cp "$OUT" "$WORK/cal.stdout"
if [ "$STATUS" -ne 0 ]; then
  fail "calibrate --validate" "exit $STATUS; $(stderr_text)"
else
  pass "calibrate --validate: exit 0"
  run "$PKMCAL" validate --model "$WORK/cal.json" --data "$VAL" --json
  if message=$(json_holds "$WORK/report.json" "
v = json.load(open('$OUT'))
r = j['validation']
assert r['poses'] == v['poses'] == 108 and r['fk_failures'] == v['fk_failures'] == 0, (r, v)
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    for s in ('mean', 'rms', 'max'):
        near(r[key][s], v[key][s], 1e-9 * v[key][s], f'{key}.{s}')" 2>&1); then
    pass "calibrate --validate: the report's validation is the validate --json of the written model"
  else
    fail "calibrate --validate: the report's validation" "$message"
  fi
  # The printed table: validate's lines, to the printed digits.
  run "$PKMCAL" validate --model "$WORK/cal.json" --data "$VAL"
  want=$(grep -E '^(error|position|orientation|euler) ' "$OUT")
  got=$(awk '/^held-out errors on /{on = 1; next} on && /^(error|position|orientation|euler) /' "$WORK/cal.stdout")
  if [ -n "$want" ] && [ "$want" = "$got" ] &&
    grep -q "^held-out errors on $(re "$VAL"): 108 poses, 0 forward-kinematics failures$" "$WORK/cal.stdout"; then
    pass "calibrate --validate: prints validate's table after its own"
  else
    fail "calibrate --validate: the printed table" "want [$want] got [$got]"
  fi
fi
rm -f "$WORK/none.json"
expect_fail 1 "calibrate --validate with a missing file: refused before the fit" \
  "$(re "$WORK/far-bad.csv")" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/none.json" --validate "$WORK/far-bad.csv"
[ ! -e "$WORK/none.json" ] && pass "calibrate --validate with a missing file writes nothing" \
  || fail "calibrate --validate with a missing file writes nothing" "none.json exists"
# Every held-out row out of reach (q1 = 5 m): nothing to validate on, exit 1, nothing written.
awk -F, -v OFS=, '/^#/ { print; next } header++ { $2 = 5 } { print }' "$VAL" >"$WORK/all-far.csv"
expect_fail 1 "calibrate --validate: a file the model assembles none of is a failure, nothing written" \
  "$(re "$WORK/all-far.csv")" "none of the 108 rows" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/none.json" --validate "$WORK/all-far.csv"
[ ! -e "$WORK/none.json" ] && pass "calibrate --validate on unreachable rows writes nothing" \
  || fail "calibrate --validate on unreachable rows writes nothing" "none.json exists"
expect_fail 1 "calibrate: --out onto the --validate file is refused" "input" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/far.csv" --validate "$WORK/far.csv"

# ---------------------------------------------------------------------------------------------
echo "# calibrate --cross-validate"

K=3
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/cv.json" \
  --report "$WORK/cv-report.json" --cross-validate $K
cp "$OUT" "$WORK/cv.stdout"
if [ "$STATUS" -ne 0 ]; then
  fail "calibrate --cross-validate $K" "exit $STATUS; $(stderr_text)"
else
  cmp -s "$WORK/cv.json" "$WORK/cal.json" && pass "calibrate --cross-validate: the model is the plain calibration's" \
    || fail "calibrate --cross-validate: the model is the plain calibration's" "differs"
  # The folds, written here: data row i (0-based) in fold i mod K.
  py - "$ID" "$WORK" "$K" <<'PY'
import sys
path, work, k = sys.argv[1], sys.argv[2], int(sys.argv[3])
header, rows = None, []
for line in open(path):
    t = line.strip()
    if not t or t.startswith("#"):
        continue
    if header is None:
        header = line
    else:
        rows.append(line)
for f in range(k):
    with open(f"{work}/train{f}.csv", "w") as out:
        out.write(header + "".join(r for i, r in enumerate(rows) if i % k != f))
    with open(f"{work}/held{f}.csv", "w") as out:
        out.write(header + "".join(r for i, r in enumerate(rows) if i % k == f))
PY
  ok=1
  for ((f = 0; f < K; f++)); do
    run "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/train$f.csv" --out "$WORK/fold$f.json" || true
    [ "$STATUS" -eq 0 ] || { ok=0; fail "cross-validation: calibrate fold $f" "$(stderr_text)"; }
    run "$PKMCAL" validate --model "$WORK/fold$f.json" --data "$WORK/held$f.csv" --json --rows
    [ "$STATUS" -eq 0 ] || { ok=0; fail "cross-validation: validate fold $f" "$(stderr_text)"; }
    cp "$OUT" "$WORK/fold$f-val.json"
  done
  if [ "$ok" = 1 ] && message=$(json_holds "$WORK/cv-report.json" "
K = $K
c = j['cross_validation']
assert c['folds'] == K, c['folds']
rows = [r for f in range(K) for r in json.load(open(f'$WORK/fold{f}-val.json'))['rows']]
assert c['poses'] == len(rows) == 108 and c['fk_failures'] == 0, (c['poses'], len(rows))
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    e = [r[key] for r in rows]
    mean, rms, mx = sum(e) / len(e), math.sqrt(sum(x * x for x in e) / len(e)), max(e)
    near(c[key]['mean'], mean, 1e-9 * mean, key + '.mean')
    near(c[key]['rms'], rms, 1e-9 * rms, key + '.rms')
    near(c[key]['max'], mx, 1e-9 * mx, key + '.max')
print('position mean %.4e m' % c['position_error_m']['mean'])" 2>&1); then
    pass "calibrate --cross-validate $K: the pooled errors of $K calibrations on the fold files ($message)"
  else
    fail "calibrate --cross-validate $K: against $K calibrations on the fold files" "${message:-}"
  fi
  grep -q "^cross-validated errors on $(re "$ID"), $K folds" "$WORK/cv.stdout" \
    && pass "calibrate --cross-validate: printed after the table" \
    || fail "calibrate --cross-validate: printed after the table" "$(head -c 400 "$WORK/cv.stdout")"
fi
for k in 1 0 109 abc -2; do
  expect_fail 2 "calibrate --cross-validate $k: a usage error" "cross-validate" -- \
    "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --out "$WORK/none.json" --cross-validate "$k"
done
# Rows 0, 2, 4, ... (fold 1 of 2) distinct; rows 1, 3, 5, ... one configuration repeated. The
# whole file determines the machine, but fold 1's training rows (the odd ones) do not.
py - "$ID" "$WORK/half-repeated.csv" <<'PY'
import sys
header, rows = None, []
for line in open(sys.argv[1]):
    t = line.strip()
    if not t or t.startswith("#"):
        continue
    if header is None:
        header = line
    else:
        rows.append(line)
out = [header]
for i, r in enumerate(rows[:54]):
    out.append(r)
    f = rows[0].split(",")
    f[0] = f"rep{i}"
    out.append(",".join(f))
open(sys.argv[2], "w").write("".join(out))
PY
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/half-repeated.csv" --out "$WORK/hr.json"
[ "$STATUS" -eq 0 ] && pass "half-repeated.csv: the whole file calibrates" \
  || fail "half-repeated.csv: the whole file calibrates" "$(stderr_text)"
rm -f "$WORK/none.json"
expect_fail 1 "calibrate --cross-validate 2: a degenerate training set names its fold" \
  "cross-validation fold 1 of 2 \(54 training rows\)" "do not determine" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/half-repeated.csv" --out "$WORK/none.json" \
  --cross-validate 2
[ ! -e "$WORK/none.json" ] && pass "a failed fold writes nothing" || fail "a failed fold writes nothing" "none.json exists"

# ---------------------------------------------------------------------------------------------
echo "# simulate --inputs, inputs files"

common=(--model "$NOMINAL" --perturb 1e-3 --noise 5e-6 --seed 4)
run "$PKMCAL" simulate "${common[@]}" --grid 3 --out "$WORK/grid.csv"
[ "$STATUS" -eq 0 ] || fail "simulate --grid 3" "$(stderr_text)"
# The grid's inputs and ids alone: an inputs file.
py - "$WORK/grid.csv" "$WORK/q.csv" <<'PY'
import sys
header, out = None, []
for line in open(sys.argv[1]):
    t = line.strip()
    if not t or t.startswith("#"):
        continue
    f = t.split(",")
    if header is None:
        header = f
    keep = [f[header.index(c)] for c in ("id", "q1", "q2", "q3")]
    out.append(",".join(keep) + "\n")
open(sys.argv[2], "w").write("".join(out))
PY
run "$PKMCAL" simulate "${common[@]}" --inputs "$WORK/q.csv" --out "$WORK/at.csv"
if [ "$STATUS" -eq 0 ] && diff <(grep -v '^#' "$WORK/grid.csv") <(grep -v '^#' "$WORK/at.csv") >/dev/null; then
  pass "simulate --inputs at the grid's rows: the grid's file, row for row and bit for bit"
else
  fail "simulate --inputs at the grid's rows" "exit $STATUS; $(stderr_text)"
fi
# Other ids, another order, no noise, the nominal machine: validating it gives ~0, and the ids
# are the inputs file's in its order.
printf '# configurations\nq3,q1,id,q2\n0.01,0,first,0.02\n\n-0.03,0.04,second,0\n0,0,centre,0\n' >"$WORK/q2.csv"
run "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/q2.csv" --out "$WORK/at2.csv" --form points
if [ "$STATUS" -eq 0 ] && message=$(py -c "$ROWS_PY
r = rows('$WORK/at2.csv')
assert [x['id'] for x in r] == ['first', 'second', 'centre'], [x['id'] for x in r]
assert [(float(x['q1']), float(x['q2']), float(x['q3'])) for x in r] == [(0, 0.02, 0.01), (0.04, 0, -0.03), (0, 0, 0)]
assert 'm1x' in r[0]" 2>&1); then
  pass "simulate --inputs: the ids and inputs of the file, in its order"
else
  fail "simulate --inputs: ids and inputs" "exit $STATUS; ${message:-}; $(stderr_text)"
fi
expect_json "simulate --inputs: the nominal machine reproduces its noise-free data" "
assert j['poses'] == 3 and j['fk_failures'] == 0, j
assert j['position_error_m']['max'] <= 1e-9, j" -- \
  "$PKMCAL" validate --model "$NOMINAL" --data "$WORK/at2.csv" --json
# A measurement file is an inputs file: its pose columns are ignored; without ids, row numbers.
run "$PKMCAL" simulate --model "$NOMINAL" --inputs "$VAL" --out "$WORK/at3.csv"
if [ "$STATUS" -eq 0 ] && message=$(py -c "$ROWS_PY
a, b = rows('$WORK/at3.csv'), rows('$VAL')
assert [x['id'] for x in a] == [x['id'] for x in b]
assert all(float(x['q1']) == float(y['q1']) for x, y in zip(a, b))" 2>&1); then
  pass "simulate --inputs on a measurement file: its ids, its pose columns ignored"
else
  fail "simulate --inputs on a measurement file" "exit $STATUS; ${message:-}; $(stderr_text)"
fi
printf 'q1,q2,q3\n0,0,0\n0.01,0,0\n' >"$WORK/noid.csv"
run "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/noid.csv" --out "$WORK/at4.csv"
if [ "$STATUS" -eq 0 ] && [ "$(grep -v '^#' "$WORK/at4.csv" | cut -d, -f1 | tr '\n' ' ')" = "id 1 2 " ]; then
  pass "simulate --inputs without ids: the rows are numbered 1, 2, ..."
else
  fail "simulate --inputs without ids" "exit $STATUS; $(stderr_text)"
fi
printf 'id,q1,q2,q3\na,0,0,0\nfar,5,0,0\nb,0.01,0,0\n' >"$WORK/q5.csv"
run "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/q5.csv" --out "$WORK/at5.csv"
if [ "$STATUS" -eq 0 ] && grep -q "skipped 1 unreachable" "$ERR" &&
  [ "$(grep -v '^#' "$WORK/at5.csv" | cut -d, -f1 | tr '\n' ' ')" = "id a b " ]; then
  pass "simulate --inputs: an unreachable row is skipped and counted"
else
  fail "simulate --inputs: an unreachable row" "exit $STATUS; $(stderr_text)"
fi
# Bad inputs files: file, line and column.
bad() {
  local name=$1 text=$2 where=$3 what=$4
  printf '%b' "$text" >"$WORK/bad.csv"
  rm -f "$WORK/none.csv"
  expect_fail 1 "simulate --inputs: $name" "^pkmcal: error: $(re "$WORK/bad.csv"):$where: " "$what" -- \
    "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/bad.csv" --out "$WORK/none.csv"
}
bad "a value that is no number" 'id,q1,q2,q3\na,0,0,0\nb,0,zero,0\n' 3:5 "q2"
bad "a non-finite value" 'id,q1,q2,q3\na,0,0,nan\n' 2:7 "q3"
bad "two signs" 'q1,q2,q3\n+-0.1,0,0\n' 2:1 "q1"
bad "an empty value" 'id,q1,q2,q3\na,0,,0\n' 2:5 "q2"
bad "an unknown column" 'id,q1,q2,q3,temp\n' 1:13 "temp"
bad "a missing column" '# inputs\nid,q1,q3\na,0,0\n' 2:1 "q2"
bad "a duplicated column" 'id,q1,q2,q3,q1\n' 1:13 "q1"
bad "too few fields" 'id,q1,q2,q3\na,0,0\n' 2:6 "fields"
bad "an empty id" 'id,q1,q2,q3\n,0,0,0\n' 2:1 "id"
printf 'id,q1,q2,q3\n' >"$WORK/bad.csv"
expect_fail 1 "simulate --inputs: no data rows" "$(re "$WORK/bad.csv"): " "no data rows" -- \
  "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/bad.csv" --out "$WORK/none.csv"
[ ! -e "$WORK/none.csv" ] && pass "simulate --inputs: a bad file writes nothing" \
  || fail "simulate --inputs: a bad file writes nothing" "none.csv exists"
expect_fail 2 "simulate --inputs with --grid: a usage error" "grid" -- \
  "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/q.csv" --grid 3 --out "$WORK/none.csv"
expect_fail 2 "simulate --inputs with --split-out: a usage error" "split-out" -- \
  "$PKMCAL" simulate --model "$NOMINAL" --inputs "$WORK/q.csv" --out "$WORK/none.csv" \
  --split-out "$WORK/none2.csv"
# calibrate and validate refuse an inputs file: no pose columns.
expect_fail 1 "validate refuses an inputs file (no pose columns), naming it" \
  "^pkmcal: error: $(re "$WORK/q.csv"):1:" "pose columns" -- \
  "$PKMCAL" validate --model "$NOMINAL" --data "$WORK/q.csv"
expect_fail 1 "calibrate refuses an inputs file (no pose columns), naming it" \
  "^pkmcal: error: $(re "$WORK/q.csv"):1:" "pose columns" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/q.csv" --out "$WORK/none.json"
expect_fail 1 "calibrate --validate refuses an inputs file" "$(re "$WORK/q.csv"):1:" "pose columns" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$ID" --validate "$WORK/q.csv" --out "$WORK/none.json"

finish
