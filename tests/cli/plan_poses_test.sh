#!/usr/bin/env bash
# `pkmcal plan-poses` on the command line (docs/pose-planning.md): the chosen inputs file,
# the predicted accuracy beside the regular grid, candidates from a file, and bad input.
#
#   bash tests/cli/plan_poses_test.sh PATH_TO_PKMCAL [PATH_TO_6PUS_PLUGIN]
#
# What is checked without pkmcal's code under test: the written file is an inputs file of
# --count distinct rows taken from the candidates (parsed here), every row within the range;
# --json's objects have predict's summary shape; the D-optimal set predicts better than the
# grid where that was measured (3-PRS whole plan, 6-UPS), the grid is kept where it predicts
# better (3-PRS --seed-only); the prediction scales with --sigma (the covariance is linear in
# the noise variance).

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$HERE/lib.sh"

if [ $# -lt 1 ] || [ $# -gt 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL [PATH_TO_6PUS_PLUGIN]" >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
PLUGIN=${2:+$(absolute "$2")}
test_setup plan-poses
cd "$WORK"

# check_inputs FILE COUNT RANGE [CANDIDATES]: FILE is an inputs file of COUNT distinct rows
# (id, q1..qN), every input within [-RANGE, RANGE], and with CANDIDATES each row is one of its
# rows (same id, same inputs).
check_inputs() {
  py - "$@" <<'PYTHON'
import sys
path, count, bound = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
def rows(p):
    lines = [l for l in open(p) if l.strip() and not l.startswith('#')]
    header = lines[0].strip().split(',')
    assert header[0] == 'id' and all(h == f'q{k}' for k, h in enumerate(header[1:], 1)), header
    return [(f[0], tuple(float(x) for x in f[1:])) for f in (l.strip().split(',') for l in lines[1:])]
got = rows(path)
assert len(got) == count, f'{len(got)} rows, expected {count}'
assert len(set(q for _, q in got)) == count, 'rows repeat'
assert all(abs(x) <= bound + 1e-12 for _, q in got for x in q), 'an input outside the range'
if len(sys.argv) > 4:
    candidates = set(rows(sys.argv[4]))
    assert all(r in candidates for r in got), 'a row that is not a candidate'
PYTHON
}

for mechanism in 3-PRS 3-RPS; do
  "$PKMCAL" init "$mechanism" --out "$mechanism.json"
done
# The mechanisms' default ranges (interface.md): 3-PRS 0.075 m.
run "$PKMCAL" plan-poses --model 3-PRS.json --count 27 --out q.csv --json
if [ "$STATUS" -eq 0 ] && [ ! -s "$ERR" ]; then pass "3-PRS plan-poses --json, quiet stderr"; else
  fail "3-PRS plan-poses --json" "status $STATUS: $(stderr_text)"; fi
cp "$OUT" prs.json
if check_inputs q.csv 27 0.075 2>"$ERR"; then pass "3-PRS chosen file: 27 distinct rows in range"; else
  fail "3-PRS chosen file" "$(stderr_text)"; fi
if json_holds prs.json '
for key in ("chosen", "grid"):
    s = j[key]
    assert s["rows"] == 27 and s["determined"] is True, s
    for q in ("position_sigma_m", "orientation_sigma_rad"):
        for stat in ("mean", "rms", "max"):
            finite(s[q][stat], key + " " + q + " " + stat)
        assert 0 < s[q]["mean"] <= s[q]["rms"] <= s[q]["max"], (key, q, s[q])
    assert s["poses"] == 729 and s["fk_failures"] == 0, s
# Measured: 0.95 (docs/pose-planning.md); the D-optimal set itself, not the grid fallback.
assert j["chosen"]["source"] == "i-optimal" and j["grid"]["source"] == "grid", j
assert j["chosen"]["position_sigma_m"]["rms"] < 0.97 * j["grid"]["position_sigma_m"]["rms"], j
assert j["chosen"]["d_criterion"] > j["grid"]["d_criterion"], j
'; then pass "3-PRS chosen predicts better than the 3x3x3 grid"; else fail "3-PRS json" "see above"; fi

# --seed-only on the 3-PRS: the D-optimal set alone predicts 4 % worse in position than the grid;
# the pose-error exchanges bring it 3 % below (docs/pose-planning.md), so it is what is written.
run "$PKMCAL" plan-poses --model 3-PRS.json --count 27 --out qs.csv --json --seed-only
cp "$OUT" prs_seed.json
if [ "$STATUS" -eq 0 ] && json_holds prs_seed.json '
assert j["chosen"]["source"] == "i-optimal", j
assert j["chosen"]["position_sigma_m"]["rms"] < j["grid"]["position_sigma_m"]["rms"], j
' && [ "$(grep -vc '^#' qs.csv)" -eq 28 ]; then pass "3-PRS --seed-only: the planned set predicts better than the grid"; else
  fail "3-PRS --seed-only" "status $STATUS: $(stderr_text)"; fi

# Linear in sigma: 4x the noise, 4x the predicted sigma (same seed, same search).
run "$PKMCAL" plan-poses --model 3-PRS.json --count 27 --out q4.csv --json --sigma 4e-5
cp "$OUT" prs4.json
if [ "$STATUS" -eq 0 ] && diff <(grep -v '^#' q.csv) <(grep -v '^#' q4.csv) >/dev/null; then
  pass "--sigma does not change the choice"; else fail "--sigma choice" "the chosen rows differ"; fi
if json_holds prs4.json '
a = json.load(open(os.path.join(sys.argv[1], "prs.json")))
for key in ("chosen", "grid"):
    near(j[key]["position_sigma_m"]["rms"], 4 * a[key]["position_sigma_m"]["rms"],
         0.05 * 4 * a[key]["position_sigma_m"]["rms"], key + " rms at 4 sigma")
'; then pass "predicted sigma scales with --sigma"; else fail "--sigma scaling" "see above"; fi

# The chosen file is an inputs file simulate --inputs takes.
run "$PKMCAL" simulate --model 3-PRS.json --inputs q.csv --out d.csv --noise 1e-5
if [ "$STATUS" -eq 0 ] && [ "$(grep -vc '^#' d.csv)" -eq 28 ]; then pass "simulate --inputs takes the plan"; else
  fail "simulate --inputs" "status $STATUS: $(stderr_text)"; fi

# Another mechanism, the staged steps alone and the whole plan.
for flag in "" --seed-only; do
  run "$PKMCAL" plan-poses --model 3-RPS.json --count 16 --out r.csv --json $flag
  cp "$OUT" rps.json
  if [ "$STATUS" -eq 0 ] && json_holds rps.json '
assert j["chosen"]["rows"] == 16
assert j["chosen"]["position_sigma_m"]["rms"] <= j["grid"]["position_sigma_m"]["rms"] * 1.000001, j
'; then pass "3-RPS $flag: chosen no worse than the grid"; else fail "3-RPS $flag" "status $STATUS: $(stderr_text)"; fi
done

# A 6-DOF machine: 40 rows of the 3^6 candidates, beside a grid of one level (the centre)
# topped up by 39 drawn rows.
"$PKMCAL" init 6-UPS --out 6-UPS.json
run "$PKMCAL" plan-poses --model 6-UPS.json --count 40 --out u.csv --json
cp "$OUT" ups.json
if [ "$STATUS" -eq 0 ] && json_holds ups.json '
assert j["chosen"]["rows"] == 40 and j["chosen"]["poses"] == 729, j
# Measured: 0.70 in position and orientation (docs/pose-planning.md).
assert j["chosen"]["source"] == "i-optimal", j
assert j["chosen"]["position_sigma_m"]["rms"] < 0.8 * j["grid"]["position_sigma_m"]["rms"], j
assert j["chosen"]["orientation_sigma_rad"]["rms"] < 0.8 * j["grid"]["orientation_sigma_rad"]["rms"], j
'; then pass "6-UPS: chosen predicts better than the grid"; else fail "6-UPS" "status $STATUS: $(stderr_text)"; fi

# A mechanism from a plugin (the out-of-tree 6-PUS), through the same generic interfaces.
if [ -n "$PLUGIN" ]; then
  "$PKMCAL" init 6-PUS --plugin "$PLUGIN" --out 6-PUS.json
  run "$PKMCAL" plan-poses --plugin "$PLUGIN" --model 6-PUS.json --count 40 --out p.csv --json
  cp "$OUT" pus.json
  if [ "$STATUS" -eq 0 ] && json_holds pus.json '
assert j["chosen"]["rows"] == 40 and j["chosen"]["determined"], j
assert j["chosen"]["position_sigma_m"]["rms"] <= j["grid"]["position_sigma_m"]["rms"], j
'; then pass "6-PUS plugin: chosen no worse than the grid"; else fail "6-PUS plugin" "status $STATUS: $(stderr_text)"; fi
fi

# Candidates from a file: 40 rows of the 3-PRS range; the chosen rows are among them, ids kept.
py - <<'PYTHON'
import random
random.seed(4)
with open("cand.csv", "w") as f:
    f.write("# candidate rows\nid,q1,q2,q3,x\n")
    for i in range(40):
        f.write("k%02d,%s,0\n" % (i, ",".join("%.6f" % random.uniform(-0.07, 0.07) for _ in range(3))))
PYTHON
sed 's/,x$//; s/,0$//' cand.csv >cand_plain.csv
run "$PKMCAL" plan-poses --model 3-PRS.json --candidates cand_plain.csv --count 20 --out qc.csv
if [ "$STATUS" -eq 0 ] && check_inputs qc.csv 20 0.07 cand_plain.csv 2>"$ERR"; then
  pass "--candidates: 20 of the file's rows, ids kept"; else fail "--candidates" "status $STATUS: $(stderr_text)"; fi
if grep -q "chosen" "$OUT" && grep -q "grid" "$OUT"; then pass "text output names chosen and grid"; else
  fail "text output" "$(tr '\n' '|' <"$OUT")"; fi

# Bad input: exit 1, one line, nothing written.
expect_fail 1 "--count below the plan's need" "needs at least [0-9]+ rows" -- \
  "$PKMCAL" plan-poses --model 3-PRS.json --count 3 --out bad.csv
if [ ! -e bad.csv ]; then pass "nothing written for too few rows"; else fail "too few rows" "bad.csv written"; fi
printf 'id,q1,q2,q3\n' >empty.csv
expect_fail 1 "empty candidate file" "empty\.csv" -- \
  "$PKMCAL" plan-poses --model 3-PRS.json --candidates empty.csv --count 20 --out bad.csv
expect_fail 1 "more rows than candidates" "only 40 of" -- \
  "$PKMCAL" plan-poses --model 3-PRS.json --candidates cand_plain.csv --count 41 --out bad.csv
printf '{"mechanism": "no-such", "nominal": {}}\n' >unknown.json
run "$PKMCAL" plan-poses --model unknown.json --count 20 --out bad.csv
if [ "$STATUS" -ne 0 ] && [ "$(line_count "$ERR")" -eq 1 ] && grep -q "no-such" "$ERR"; then
  pass "unknown mechanism refused ($STATUS)"; else fail "unknown mechanism" "status $STATUS: $(stderr_text)"; fi
expect_fail 1 "output over an input" "cand_plain" -- \
  "$PKMCAL" plan-poses --model 3-PRS.json --candidates cand_plain.csv --count 20 --out cand_plain.csv
if [ ! -e bad.csv ]; then pass "nothing written on failure"; else fail "failure" "bad.csv written"; fi

# Usage errors: exit 2.
expect_fail 2 "missing --count" "count" -- "$PKMCAL" plan-poses --model 3-PRS.json --out u.csv
expect_fail 2 "--candidates with --range" "range|candidates" -- \
  "$PKMCAL" plan-poses --model 3-PRS.json --candidates cand_plain.csv --range 0.05 --count 20 --out u.csv
expect_fail 2 "--sigma 0" "sigma" -- "$PKMCAL" plan-poses --model 3-PRS.json --count 27 --sigma 0 --out u.csv
expect_fail 2 "--count -1" "count" -- "$PKMCAL" plan-poses --model 3-PRS.json --count -1 --out u.csv
finish
