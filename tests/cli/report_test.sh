#!/usr/bin/env bash
# `pkmcal report` (docs/report.md) for one built-in mechanism per run, from simulated data with
# one planted blunder, and what `calibrate --report` records for it:
#
#   bash tests/cli/report_test.sh PATH_TO_PKMCAL MECHANISM
#
# The report's `residuals` must have one entry per data row with its id and file line (read
# from the CSV here), the planted row must be the outlier --robust names and have the largest
# norm of the block it is named in, that norm its residual_m; `parameters` must hold nominal and identified values of
# the same sizes. The page must be well-formed XML (xmllint) and self-contained: no URL, no
# script, no href or src, no url( or @import in styles. Bad inputs: exit 1, one line naming the
# file, and the output (a file there before) left as it was.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
P=$(absolute "$1")
MECH=$2
test_setup report
cd "$WORK"
case $MECH in
  6-UPS|6-RUS) GRID=3 ;;
  *) GRID=5 ;;
esac

run "$P" init "$MECH" --out m.json
[ "$STATUS" -eq 0 ] || fail "$MECH: init" "$(stderr_text)"
run "$P" simulate --model m.json --perturb 5e-4 --noise 2e-6 --seed 11 --grid $GRID \
  --out clean.csv --split-out val.csv
[ "$STATUS" -eq 0 ] || fail "$MECH: simulate" "$(stderr_text)"
# The blunder: 3 mm on the x of the 4th data row. Prints "id:line" of that row.
PLANTED=$(py - <<'PYTHON'
lines = open("clean.csv").read().splitlines(True)
data = [k for k, l in enumerate(lines) if l.strip() and not l.startswith("#")][1:]  # past header
k = data[3]
cells = lines[k].rstrip("\n").split(",")
cells[-7] = repr(float(cells[-7]) + 3e-3)  # x of the pose form (x,y,z,qw,qx,qy,qz)
lines[k] = ",".join(cells) + "\n"
open("id.csv", "w").write("".join(lines))
print(f"{cells[0]}:{k + 1}")
PYTHON
)
expect_ok "$MECH: calibrate --robust --report" -- "$P" calibrate --model m.json --data id.csv \
  --robust --report r.json --out cal.json
run "$P" validate --model m.json --data val.csv --json --rows
cp "$OUT" v0.json
run "$P" validate --model cal.json --data val.csv --json --rows
cp "$OUT" v1.json

if json_holds r.json "
lines = open('id.csv').read().splitlines()
want = []  # (id, line) of every data row, from the file itself
header = None
for n, l in enumerate(lines, 1):
    if not l.strip() or l.startswith('#'): continue
    if header is None: header = l; continue
    want.append((l.split(',')[0], n))
res = j['residuals']
got = [(r['id'], r['line']) for r in res['rows']]
assert got == want, (got[:3], want[:3])
blocks = res['blocks']
assert len(blocks) == sum(len(s['limbs']) for s in j['stages']), blocks
for r in res['rows']:
    assert len(r['norms']) == len(blocks)
planted_id, planted_line = '$PLANTED'.split(':')
outliers = j['outliers']
assert [(o['id'], o['line']) for o in outliers] == [(planted_id, int(planted_line))], outliers
o = outliers[0]
b = [k for k, bl in enumerate(blocks) if bl['stage'] == o['stage'] and bl['limb'] == o['limb']][0]
norms = [r['norms'][b] for r in res['rows']]
worst = max(range(len(norms)), key=lambda k: norms[k])
assert res['rows'][worst]['id'] == planted_id, (blocks[b], res['rows'][worst]['id'])
near(norms[worst], o['residual_m'], 1e-9 * o['residual_m'], 'the outlier residual')
ps = j['parameters']
assert ps, 'no parameters'
for p in ps:
    assert len(p['nominal']) == len(p['identified']) > 0, p
    assert p['std_dev'], p
assert any(abs(a - b) > 1e-5 for p in ps for a, b in zip(p['nominal'], p['identified'])), \
    'no parameter moved from nominal'"; then
  pass "$MECH: the report records residuals per row and the parameters"
else fail "$MECH: the report records residuals per row and the parameters" \
  "$(json_holds r.json 'pass' 2>&1 | tail -1)"; fi

expect_ok "$MECH: report" -- "$P" report --report r.json --model cal.json --html out.html \
  --before v0.json --after v1.json
if ! command -v xmllint >/dev/null; then
  fail "$MECH: the page is well-formed (xmllint)" "xmllint (Debian: libxml2-utils) is not installed"
elif xmllint --noout out.html 2>xml.err; then pass "$MECH: the page is well-formed (xmllint)"
else fail "$MECH: the page is well-formed (xmllint)" "$(head -3 xml.err | tr '\n' '|')"; fi
if py - "$PLANTED" <<'PYTHON'
import re, sys
page = open("out.html").read()
low = page.lower()
for bad in ("http:", "https:", "<script", "href=", "src=", "url(", "@import", "<link", "<img"):
    assert bad not in low, f"the page has {bad}"
for section in ("Stages", "Residuals per row and limb", "Convergence",
                "Parameters: deviations from nominal", "Singular values",
                "Errors before and after calibration", "Outliers (1)"):
    assert f">{section}<" in page, f"no section {section}"
assert page.count("<svg") >= 6, page.count("<svg")
assert 'class="marked"' in page, "no marked outlier"
assert 'class="error-bar"' in page, "no error bars"
# The report has a covariance: the predicted-error map (predict's propagation on a q1 x q2 grid).
assert "Position error predicted from the parameter covariance" in page, "no predicted-error map"
planted_id = sys.argv[1].split(":")[0]
assert f"<td>{planted_id}</td>" in page, "the outlier table does not name the planted row"
PYTHON
then pass "$MECH: the page is self-contained and has every section"
else fail "$MECH: the page is self-contained and has every section" "see above"; fi

# Bad inputs: one line naming the file, exit 1, the output untouched.
echo sentinel >keep.html
expect_fail 1 "$MECH: a report that is not a calibrate report" "^pkmcal: .*v0\.json.*not a calibrate report" -- \
  "$P" report --report v0.json --model cal.json --html keep.html
printf '{"mechanism": "%s", "stages": [' "$MECH" >broken.json
expect_fail 1 "$MECH: a report that is not JSON" "broken\.json:1:[0-9]+: invalid JSON" -- \
  "$P" report --report broken.json --model cal.json --html keep.html
OTHER=3-RPS
[ "$MECH" = 3-RPS ] && OTHER=3-PRS
run "$P" init "$OTHER" --out other.json
expect_fail 1 "$MECH: a model of another mechanism" "other\.json.*$OTHER" -- \
  "$P" report --report r.json --model other.json --html keep.html
expect_fail 1 "$MECH: a missing report" "missing\.json" -- \
  "$P" report --report missing.json --model cal.json --html keep.html
expect_fail 1 "$MECH: --before that is no validate output" "r\.json.*validate" -- \
  "$P" report --report r.json --model cal.json --html keep.html --before r.json --after v1.json
expect_fail 2 "$MECH: --before without --after" "--before and --after" -- \
  "$P" report --report r.json --model cal.json --html keep.html --before v0.json
if [ "$(cat keep.html)" = sentinel ] && [ -z "$(ls -A . | grep pkmcal-tmp)" ]; then
  pass "$MECH: failed runs leave the output as it was"
else fail "$MECH: failed runs leave the output as it was" "keep.html changed or a temporary left"; fi
finish
