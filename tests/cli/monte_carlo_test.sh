#!/usr/bin/env bash
# `pkmcal monte-carlo` on the command line (docs/uncertainty.md, "Checking a plan before
# measuring"): a pose plan's accuracy and predicted uncertainty against a known truth.
#
#   bash tests/cli/monte_carlo_test.sh PATH_TO_PKMCAL
#
# What is checked without monte-carlo's own arithmetic: the predicted RMS sigma is within
# +-30 % of the actual RMS error against the known true machine (3-PRS whole plan and
# --seed-only, 3-RPS), with the ratio's standard error small enough for that band to mean
# something; one draw is redone by hand with simulate, calibrate, predict and validate, and its
# numbers, computed here from their --json --rows output, are the command's for that draw; the
# summary is recomputed here from --per-draw; same seed, same bytes; another seed, other
# numbers; --json agrees with the text; progress on stderr only on a terminal; bad input.

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$HERE/lib.sh"

if [ $# -ne 1 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL" >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
test_setup monte-carlo
cd "$WORK"

"$PKMCAL" init 3-PRS --out nominal.json
"$PKMCAL" init 3-RPS --out rps-nominal.json
# The true machines: manufacturing errors of ~1 mm, in the frames of their reflectors.
"$PKMCAL" simulate --model nominal.json --grid 2 --perturb 1e-3 --seed 5 --out junk.csv \
  --truth-out truth.json
"$PKMCAL" simulate --model rps-nominal.json --grid 2 --perturb 1e-3 --seed 7 --out junk.csv \
  --truth-out rps-truth.json
# The plan: the 27 rows of the 3x3x3 grid (a measurement file is an inputs file too); the
# check rows: the 5x5x5 grid, most of them not in the plan.
"$PKMCAL" simulate --model nominal.json --grid 3 --out q.csv
"$PKMCAL" simulate --model nominal.json --grid 5 --out c.csv
"$PKMCAL" simulate --model rps-nominal.json --grid 3 --out rps-q.csv

BASE=("$PKMCAL" monte-carlo --model nominal.json --truth truth.json --inputs q.csv)
MC=("${BASE[@]}" --noise 1e-5)

# --- against the known truth -----------------------------------------------------------------
# ratio_ok FILE: predicted / actual within +-30 % in position and orientation, 3 standard
# errors inside the band; the summary is that of the draws in --per-draw (recomputed here).
ratio_ok='
assert j["failed_draws"] == 0, j["failed"]
draws = j["per_draw"]
assert len(draws) == j["draws"]
for key, unit in (("position", "m"), ("orientation", "rad")):
    o = j[key]
    pred = [d[f"{key}_predicted_rms_{unit}"] ** 2 for d in draws]
    act = [d[f"{key}_actual_rms_{unit}"] ** 2 for d in draws]
    n = len(draws)
    p_rms, a_rms = math.sqrt(sum(pred) / n), math.sqrt(sum(act) / n)
    near(o[f"predicted_rms_{unit}"], p_rms, 1e-9 * p_rms, key + " predicted rms")
    near(o[f"actual_rms_{unit}"], a_rms, 1e-9 * a_rms, key + " actual rms")
    near(o["ratio"], p_rms / a_rms, 1e-9, key + " ratio")
    mean_act = sum(d[f"{key}_actual_mean_{unit}"] for d in draws) / n
    near(o[f"actual_mean_{unit}"], mean_act, 1e-9 * mean_act, key + " actual mean")
    # the sampling error of the actual RMS alone, se(mean sq) / (2 mean sq): the command s
    # ratio_se adds the predicted side (delta method), which moves it by a few percent
    m = sum(act) / n
    sd = math.sqrt(sum((a - m) ** 2 for a in act) / (n - 1))
    se = sd / math.sqrt(n) / (2 * m) * o["ratio"]
    assert 0.7 * se < o["ratio_se"] < 1.3 * se, (key, o["ratio_se"], se)
    assert 3 * o["ratio_se"] < 0.3, (key, "too few draws for the band", o["ratio_se"])
    assert 0.7 < o["ratio"] < 1.3, (key, "predicted / actual", o["ratio"])
    # the nominal is ~1 mm and ~5 mrad off the truth
    assert a_rms < (1e-4 if key == "position" else 1e-3), (key, "no calibration: rms", a_rms)
'
for plan in whole seed-only; do
  flags=()
  if [ "$plan" = seed-only ]; then flags=(--seed-only); fi
  expect_ok "3-PRS $plan: 80 draws" -- "${MC[@]}" --check c.csv --draws 80 "${flags[@]}" \
    --json --per-draw
  cp "$OUT" "prs-$plan.json"
  if why=$(json_holds "prs-$plan.json" "$ratio_ok" 2>&1); then
    pass "3-PRS $plan: predicted within 30 % of the known truth's error"
  else fail "3-PRS $plan: predicted against actual" "$why"; fi
done
expect_ok "3-RPS whole plan: 40 draws" -- "$PKMCAL" monte-carlo --model rps-nominal.json \
  --truth rps-truth.json --inputs rps-q.csv --noise 5e-6 --draws 40 --json --per-draw
cp "$OUT" rps.json
if why=$(json_holds rps.json "$ratio_ok" 2>&1); then
  pass "3-RPS whole plan: predicted within 30 % of the known truth's error"
else fail "3-RPS: predicted against actual" "$why"; fi

# --- one draw by hand: simulate, calibrate, predict, validate ----------------------------------
SEED=$(py -c 'import json, sys; print(json.load(open(sys.argv[1]))["per_draw"][2]["seed"])' \
  prs-whole.json)
"$PKMCAL" simulate --model truth.json --inputs q.csv --noise 1e-5 --form points --seed "$SEED" \
  --out draw.csv
"$PKMCAL" calibrate --model nominal.json --data draw.csv --out cal.json --report report.json \
  >/dev/null
"$PKMCAL" predict --model cal.json --report report.json --data c.csv --json --rows >predict.json
"$PKMCAL" simulate --model truth.json --inputs c.csv --noise 0 --form pose --out exact.csv
"$PKMCAL" validate --model cal.json --data exact.csv --json --rows >validate.json
if why=$(py - prs-whole.json predict.json validate.json <<'PYTHON' 2>&1
import json, math, sys
draw = json.load(open(sys.argv[1]))["per_draw"][2]
sig = json.load(open(sys.argv[2]))["rows"]
val = json.load(open(sys.argv[3]))["rows"]
assert len(sig) == len(val) == 125, (len(sig), len(val))
def rms(v): return math.sqrt(sum(x * x for x in v) / len(v))
want = {
    "position_predicted_rms_m": rms([r["position_sigma_m"] for r in sig]),
    "orientation_predicted_rms_rad": rms([r["orientation_sigma_rad"] for r in sig]),
    "position_actual_rms_m": rms([r["position_error_m"] for r in val]),
    "orientation_actual_rms_rad": rms([r["orientation_error_rad"] for r in val]),
    "position_actual_mean_m": sum(r["position_error_m"] for r in val) / len(val),
    "orientation_actual_mean_rad": sum(r["orientation_error_rad"] for r in val) / len(val),
}
for key, value in want.items():
    assert abs(draw[key] - value) <= 1e-9 * value, (key, draw[key], value)
PYTHON
); then pass "draw 3 is what simulate, calibrate, predict and validate give"; else
  fail "draw 3 by hand" "$why"; fi

# --- determinism, text and JSON ----------------------------------------------------------------
"${MC[@]}" --draws 6 >a.txt
"${MC[@]}" --draws 6 >b.txt
"${MC[@]}" --draws 6 --seed 0 >c.txt
"${MC[@]}" --draws 6 --seed 1 >d.txt
"${MC[@]}" --draws 6 --json >a.json
if cmp -s a.txt b.txt && cmp -s a.txt c.txt; then pass "same seed (default 0): same bytes"; else
  fail "same seed" "the outputs differ"; fi
if ! cmp -s a.txt d.txt; then pass "another seed: another output"; else
  fail "another seed" "the same output"; fi
if why=$(py - a.txt a.json <<'PYTHON' 2>&1
import json, re, sys
text = open(sys.argv[1]).read()
j = json.load(open(sys.argv[2]))
assert j["draws"] == 6 and j["failed_draws"] == 0 and j["rows"] == 27, j
assert re.search(r"6 draws of the 27 rows of q\.csv", text), text
assert "failed draws: 0" in text, text
for key, unit in (("position", "m"), ("orientation", "rad")):
    line = next(l for l in text.splitlines() if l.strip().startswith(key))
    nums = [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]\d+)?", line)]
    o = j[key]
    want = [o[f"predicted_rms_{unit}"], o[f"actual_rms_{unit}"], o[f"actual_mean_{unit}"],
            o[f"actual_mean_se_{unit}"], o["ratio"], o["ratio_se"]]
    assert len(nums) == 6, line
    for got, w, digits in zip(nums, want, (4, 4, 4, 2, None, None)):
        tol = 0.0006 if digits is None else 0.6 * 10 ** -digits * abs(w)
        assert abs(got - w) <= tol, (key, got, w, line)
PYTHON
); then pass "--json agrees with the text"; else fail "--json against the text" "$why"; fi

# --- progress: only on a terminal --------------------------------------------------------------
run "${MC[@]}" --draws 3
cp "$OUT" notty.txt
if [ "$STATUS" -eq 0 ] && [ ! -s "$ERR" ]; then pass "no terminal: nothing on stderr"; else
  fail "no terminal" "status $STATUS, stderr: $(stderr_text)"; fi
if command -v script >/dev/null && script -qc true /dev/null </dev/null >/dev/null 2>&1; then
  command_line=$(printf '%q ' "${MC[@]}" --draws 3)
  script -qc "$command_line >tty.out" tty.log </dev/null >/dev/null 2>&1 || true
  if grep -q 'monte-carlo: draw 1/3' tty.log; then
    pass "on a terminal: 'monte-carlo: draw i/N' on stderr"
  else fail "on a terminal" "no progress line in: $(tr '\r\n' '||' <tty.log | cut -c1-300)"; fi
  if cmp -s tty.out notty.txt; then pass "on a terminal: stdout as without one"; else
    fail "on a terminal" "stdout differs from the run without a terminal"; fi
else
  echo "SKIP progress on a terminal: script(1) is not available or has no pseudo-terminal"
fi

# --- bad input -----------------------------------------------------------------------------------
printf 'id,q1,q2,q3\n' >header-only.csv
: >empty.csv
expect_fail 2 "--draws 1" "--draws" "outside \[2," -- "${MC[@]}" --draws 1
expect_fail 2 "--draws -3" "--draws" "negative" -- "${MC[@]}" --draws -3
expect_fail 2 "--noise -1" "--noise" -- "${BASE[@]}" --draws 4 --noise -1
expect_fail 2 "--noise inf" "--noise" "finite" -- "${BASE[@]}" --draws 4 --noise inf
expect_fail 2 "--noise nan" "--noise" -- "${BASE[@]}" --draws 4 --noise nan
expect_fail 2 "--noise 0" "--noise 0" "degenerate" -- "${BASE[@]}" --draws 4 --noise 0
expect_fail 2 "--form euler" "--form" "euler" -- "${MC[@]}" --draws 4 --form euler
expect_fail 2 "no --truth" "--truth" -- "$PKMCAL" monte-carlo --model nominal.json --inputs q.csv \
  --noise 1e-5 --draws 4
expect_fail 2 "--per-draw without --json" "per-draw" -- "${MC[@]}" --draws 4 --per-draw
expect_fail 1 "truth of another mechanism" "rps-truth\.json" "3-RPS" "3-PRS" -- \
  "$PKMCAL" monte-carlo --model nominal.json --truth rps-truth.json --inputs q.csv --noise 1e-5 \
  --draws 4
expect_fail 1 "inputs with a header only" "header-only\.csv" "no data rows" -- \
  "$PKMCAL" monte-carlo --model nominal.json --truth truth.json --inputs header-only.csv \
  --noise 1e-5 --draws 4
expect_fail 1 "an empty inputs file" "empty\.csv" -- \
  "$PKMCAL" monte-carlo --model nominal.json --truth truth.json --inputs empty.csv \
  --noise 1e-5 --draws 4
expect_fail 1 "an empty check file" "empty\.csv" -- "${MC[@]}" --draws 4 --check empty.csv
expect_fail 1 "a missing truth file" "missing\.json" -- \
  "$PKMCAL" monte-carlo --model nominal.json --truth missing.json --inputs q.csv --noise 1e-5 \
  --draws 4
# Too few plan rows for the plan: every draw fails, named.
# (awk, not grep | head: under pipefail head's early exit can kill grep with SIGPIPE, status 141)
awk '!/^#/ && n++ < 4' q.csv >three.csv
expect_fail 1 "3 plan rows: every draw fails" "4 of 4 draws failed" "draw 1 \(seed [0-9]+\)" -- \
  "$PKMCAL" monte-carlo --model nominal.json --truth truth.json --inputs three.csv \
  --noise 1e-5 --draws 4

finish
