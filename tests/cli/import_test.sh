#!/usr/bin/env bash
# `pkmcal import` against docs/import-map.md and the contract (interface.md section 3).
#
#   bash tests/cli/import_test.sh PATH_TO_PKMCAL EXAMPLE_DIR
#
# EXAMPLE_DIR is examples/stewart_mocap (poses_108.csv, map.json, design.json). Other inputs
# are made in a temporary folder, removed on exit. Expected values are computed here from the
# foreign numbers by hand formulas (python3), not taken from pkmcal. Prints "PASS name" or
# "FAIL name: details" per check, then "N passed, M failed"; exits 0 iff every check passed.

set -u

if [ $# -ne 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL EXAMPLE_DIR" >&2
  exit 2
fi
PKMCAL=$1
EXAMPLE=$2
[ -x "$PKMCAL" ] || { echo "$0: $PKMCAL is not an executable" >&2; exit 2; }
for f in poses_108.csv map.json design.json; do
  [ -r "$EXAMPLE/$f" ] || { echo "$0: $EXAMPLE/$f is missing" >&2; exit 2; }
done
command -v python3 >/dev/null || { echo "$0: python3 is needed" >&2; exit 2; }

WORK=$(mktemp -d -t pkmcal-import.XXXXXX) || exit 2
trap 'rm -rf "$WORK"' EXIT
OUT=$WORK/stdout
ERR=$WORK/stderr

passed=0
failed=0
pass() { echo "PASS $1"; passed=$((passed + 1)); }
fail() { echo "FAIL $1: $2"; failed=$((failed + 1)); }
stderr_text() { tr '\n' '|' <"$ERR" | cut -c1-500; }
run() {
  "$@" >"$OUT" 2>"$ERR"
  STATUS=$?
}

# expect_fail STATUS NAME OUTFILE PATTERN... -- COMMAND...
#   Exit STATUS, nothing on stdout, one line on stderr matching every PATTERN (grep -E), and
#   OUTFILE not created (or, if it existed, unchanged).
expect_fail() {
  local want=$1 name=$2 outfile=$3
  shift 3
  local patterns=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do
    patterns+=("$1")
    shift
  done
  shift
  local before=absent
  [ -e "$outfile" ] && before=$(cksum <"$outfile")
  run "$@"
  local problems="" lines p after=absent
  [ "$STATUS" -eq "$want" ] || problems+="exit status $STATUS, expected $want; "
  lines=$(awk 'END { print NR }' "$ERR")
  [ "$lines" -eq 1 ] || problems+="$lines lines on stderr, expected 1; "
  [ -s "$OUT" ] && problems+="stdout is not empty; "
  [ -e "$outfile" ] && after=$(cksum <"$outfile")
  [ "$before" = "$after" ] || problems+="$outfile was written; "
  for p in "${patterns[@]}"; do
    grep -Eq -- "$p" "$ERR" || problems+="stderr does not match /$p/; "
  done
  # No temporary file left beside the output.
  if ls -A "$(dirname "$outfile")" | grep -q '\.tmp'; then problems+="a temporary file is left; "; fi
  if [ -z "$problems" ]; then pass "$name"; else fail "$name" "${problems}stderr: $(stderr_text)"; fi
}

# expect_python NAME CODE ARGS...: python3 CODE with ARGS must exit 0 (asserts hold).
expect_python() {
  local name=$1 code=$2
  shift 2
  local message
  if message=$(python3 -c "$code" "$@" 2>&1); then pass "$name"; else fail "$name" "$message"; fi
}

# Reads our CSV: header names and rows (comments skipped).
READ_OURS='
import csv, math, sys
def ours(path):
    lines = [l for l in open(path) if l.strip() and not l.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], rows[1:]
def close(a, b, tol, what):
    assert abs(a - b) <= tol, f"{what}: {a!r}, expected {b!r}"
'

# --- The real example: the Stewart platform's motion capture ------------------------------
IMPORTED=$WORK/imported.csv
run "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$EXAMPLE/map.json" --out "$IMPORTED"
if [ "$STATUS" -eq 0 ] && [ -s "$IMPORTED" ] && [ ! -s "$ERR" ]; then
  pass "import: stewart_mocap exits 0, writes the file"
else
  fail "import: stewart_mocap exits 0, writes the file" "status $STATUS; $(stderr_text)"
fi

expect_python "import: stewart_mocap rows by hand (revolutions x m/rev, mm, scalar last)" "$READ_OURS"'
header, rows = ours(sys.argv[1])
assert header == ["id"] + [f"q{k}" for k in range(1, 7)] + "x y z qw qx qy qz".split(), header
assert len(rows) == 108, len(rows)
foreign = list(csv.reader(open(sys.argv[2])))
names = foreign[0]
ratio = [0.001 / r for r in (0.01321144, 0.01404560, 0.01382330, 0.01412411, 0.01416007,
                             0.01403256)]
for k, (row, f) in enumerate(zip(rows, foreign[1:])):
    v = dict(zip(names, map(float, f)))
    assert row[0] == str(k + 2), row[0]          # no id column: the line number
    for leg in range(6):
        close(float(row[1 + leg]), v[f"leg_length_{leg + 1}"] * ratio[leg], 1e-15, f"q{leg+1}")
    for i, c in enumerate("xyz"):
        close(float(row[7 + i]), v[f"position_{c}"] / 1000, 1e-15, c)
    q = [v["orientation_w"], v["orientation_x"], v["orientation_y"], v["orientation_z"]]
    n = math.sqrt(sum(t * t for t in q))
    s = 1 if q[0] >= 0 else -1
    for i in range(4):
        close(float(row[10 + i]), s * q[i] / n, 1e-12, "qwxyz"[i + 1 if i else 0])
' "$IMPORTED" "$EXAMPLE/poses_108.csv"

run "$PKMCAL" validate --model "$EXAMPLE/design.json" --data "$IMPORTED" --json
if [ "$STATUS" -eq 0 ] && python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
assert j["poses"] == 108 and j["fk_failures"] == 0, j
# The design model is centimetres off (undocumented zero lengths), not metres.
assert 0.005 < j["position_error_m"]["mean"] < 0.2, j
' "$OUT"; then
  pass "validate: the design model on the imported file ($(tr -d '\n' <"$OUT" | cut -c1-160))"
else
  fail "validate: the design model on the imported file" "status $STATUS; $(cat "$OUT") $(stderr_text)"
fi

# --- Doc examples (docs/import-map.md) ------------------------------------------------------
printf 'Tracker export v2.1\nDate: 2026-03-04\nframe\ts1\ts2\ts3\tX\tY\tZ\tYaw\tPitch\tRoll\n-\tmm\tmm\tmm\tin\tin\tin\tdeg\tdeg\tdeg\nf001\t12.5\t-3.0\t7.25\t0.5\t1.0\t30.0\t10.0\t-2.5\t0.75\n' >"$WORK/tracker.tsv"
cat >"$WORK/tracker.json" <<'EOF'
{
  "format": {"delimiter": "\t", "skip_lines": 2, "skip_after_header": 1},
  "id": "frame",
  "inputs": {"unit": "mm", "columns": ["s1", "s2", "s3"]},
  "pose": {
    "position": {"unit": "inch", "columns": ["X", "Y", {"column": "Z", "offset": -0.5}]},
    "orientation": {"type": "euler", "sequence": "ZYX", "unit": "deg",
                    "columns": ["Yaw", "Pitch", "Roll"]}
  }
}
EOF
run "$PKMCAL" import --data "$WORK/tracker.tsv" --map "$WORK/tracker.json" --out "$WORK/tracker.csv"
expect_python "import: tab-separated tracker, inches, Euler ZYX in degrees (doc example)" "$READ_OURS"'
header, rows = ours(sys.argv[1])
assert len(rows) == 1, rows
r = rows[0]
assert r[0] == "f001", r
for got, want in zip(r[1:7], [0.0125, -0.003, 0.00725, 0.0127, 0.0254, 30 * 0.0254 - 0.5]):
    close(float(got), want, 1e-15, "value")
d = math.pi / 180
def rz(t): return [[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]]
def ry(t): return [[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]]
def rx(t): return [[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]]
def mul(a, b): return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
R = mul(mul(rz(10 * d), ry(-2.5 * d)), rx(0.75 * d))
w, x, y, z = map(float, r[7:11])
Q = [[1 - 2*(y*y + z*z), 2*(x*y - w*z), 2*(x*z + w*y)],
     [2*(x*y + w*z), 1 - 2*(x*x + z*z), 2*(y*z - w*x)],
     [2*(x*z - w*y), 2*(y*z + w*x), 1 - 2*(x*x + y*y)]]
for i in range(3):
    for j in range(3):
        close(Q[i][j], R[i][j], 1e-14, f"R[{i}][{j}]")
' "$WORK/tracker.csv"

printf '# t, motor1, motor2, motor3, x, y, z, qw, qx, qy, qz\n0.00, 1.25, -0.5, 3.0, 0.01, -0.02, 0.48, 1, 0, 0, 0\n' >"$WORK/log.csv"
cat >"$WORK/log.json" <<'EOF'
{
  "format": {"header": false},
  "inputs": {"unit": "rev", "ratio": 0.12566370614359174, "columns": [2, 3, 4]},
  "pose": {
    "position": {"unit": "m", "columns": [5, {"column": 6, "scale": -1}, 7]},
    "orientation": {"type": "quaternion", "order": "wxyz", "columns": [8, 9, 10, 11]}
  }
}
EOF
run "$PKMCAL" import --data "$WORK/log.csv" --map "$WORK/log.json" --out "$WORK/log-ours.csv"
expect_python "import: header-less controller log, revolute revolutions, sign flip (doc example)" "$READ_OURS"'
header, rows = ours(sys.argv[1])
assert header[:4] == ["id", "q1", "q2", "q3"] and len(rows) == 1, (header, rows)
r = rows[0]
assert r[0] == "2", r
for got, want in zip(r[1:7], [1.25 * 2 * math.pi / 50, -0.5 * 2 * math.pi / 50,
                              3.0 * 2 * math.pi / 50, 0.01, 0.02, 0.48]):
    close(float(got), want, 1e-15, "value")
' "$WORK/log-ours.csv"

# --- Refusals: file:line:col, exit 1, nothing written --------------------------------------
TARGET=$WORK/out.csv
printf '{\n  "inputs": {"unit": "rev", "ratio": 0.07, "columns": [1]},\n  "pose": {"postion": {}}\n}\n' \
  >"$WORK/typo.json"
expect_fail 1 "bad map: unknown key at its line:col" "$TARGET" \
  "typo\.json:3:12: unknown key 'postion' in 'pose'" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$WORK/typo.json" --out "$TARGET"

printf '{"inputs": {"unit": "rev", "ratio": 0.07,\n "columns": [1, 2' >"$WORK/broken.json"
expect_fail 1 "bad map: invalid JSON at its line:col" "$TARGET" \
  "broken\.json:2:[0-9]+: invalid JSON" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$WORK/broken.json" --out "$TARGET"

sed 's/"leg_length_6"\]/]/; s/"leg_length_5",/"leg_length_5"/' "$EXAMPLE/map.json" >"$WORK/five.json"
expect_fail 1 "bad map: 6 ratios for 5 columns" "$TARGET" \
  "five\.json:[0-9]+:[0-9]+: inputs\.ratio: expected 5 numbers" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$WORK/five.json" --out "$TARGET"

sed 's/"position_y"/"position_q"/' "$EXAMPLE/map.json" >"$WORK/missing.json"
expect_fail 1 "bad map: a column the file lacks, named with both places" "$TARGET" \
  "poses_108\.csv:1:1: no column 'position_q' in the header \(the map takes it for y, .*missing\.json:[0-9]+:[0-9]+\)" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$WORK/missing.json" --out "$TARGET"

# Line 5 of the file (data row 4): its 8th field (position_y) made non-numeric.
awk -F, 'BEGIN { OFS = "," } NR == 5 { $8 = "n/a" } { print }' "$EXAMPLE/poses_108.csv" \
  >"$WORK/bad-value.csv"
col=$(awk -F, 'NR == 5 { print length($1 FS $2 FS $3 FS $4 FS $5 FS $6 FS $7 FS) + 1 }' \
  "$WORK/bad-value.csv")
expect_fail 1 "bad value: file:line:col and both column names" "$TARGET" \
  "bad-value\.csv:5:$col: column 'position_y' \(y\): 'n/a' is not a number" -- \
  "$PKMCAL" import --data "$WORK/bad-value.csv" --map "$EXAMPLE/map.json" --out "$TARGET"

# Two signs are no number (the contract's CSV refuses "+-0.1"; the importer read it as -0.1).
awk -F, 'BEGIN { OFS = "," } NR == 5 { $8 = "+-0.1" } { print }' "$EXAMPLE/poses_108.csv" \
  >"$WORK/two-signs.csv"
expect_fail 1 "bad value: two signs" "$TARGET" \
  "two-signs\.csv:5:$col: column 'position_y' \(y\): '\+-0\.1' is not a number" -- \
  "$PKMCAL" import --data "$WORK/two-signs.csv" --map "$EXAMPLE/map.json" --out "$TARGET"

awk -F, 'BEGIN { OFS = "," } NR == 9 { $13 = "1.5" } { print }' "$EXAMPLE/poses_108.csv" \
  >"$WORK/bad-quaternion.csv"
expect_fail 1 "bad value: quaternion off unit norm" "$TARGET" \
  "bad-quaternion\.csv:9:[0-9]+: bad quaternion: norm" -- \
  "$PKMCAL" import --data "$WORK/bad-quaternion.csv" --map "$EXAMPLE/map.json" --out "$TARGET"

awk -F, 'BEGIN { OFS = "," } NR == 3 { $2 = "inf" } { print }' "$EXAMPLE/poses_108.csv" \
  >"$WORK/bad-inf.csv"
expect_fail 1 "bad value: non-finite" "$TARGET" \
  "bad-inf\.csv:3:[0-9]+: column 'leg_length_2' \(q2\): non-finite value 'inf'" -- \
  "$PKMCAL" import --data "$WORK/bad-inf.csv" --map "$EXAMPLE/map.json" --out "$TARGET"

# An existing output survives a failed import unchanged.
echo "keep me" >"$TARGET"
expect_fail 1 "bad value: an existing output is left as it was" "$TARGET" \
  "bad-value\.csv:5:" -- \
  "$PKMCAL" import --data "$WORK/bad-value.csv" --map "$EXAMPLE/map.json" --out "$TARGET"

cp "$EXAMPLE/poses_108.csv" "$WORK/inplace.csv"
expect_fail 1 "never over an input" "$WORK/inplace.csv" "inplace\.csv" -- \
  "$PKMCAL" import --data "$WORK/inplace.csv" --map "$EXAMPLE/map.json" --out "$WORK/inplace.csv"

expect_fail 1 "a missing data file" "$WORK/none.csv" "nonexistent\.csv" -- \
  "$PKMCAL" import --data "$WORK/nonexistent.csv" --map "$EXAMPLE/map.json" --out "$WORK/none.csv"

# --- Usage errors: exit 2 -------------------------------------------------------------------
expect_fail 2 "usage: --map missing" "$WORK/u.csv" "map" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --out "$WORK/u.csv"
expect_fail 2 "usage: unknown option" "$WORK/u.csv" "frobnicate" -- \
  "$PKMCAL" import --data "$EXAMPLE/poses_108.csv" --map "$EXAMPLE/map.json" \
  --out "$WORK/u.csv" --frobnicate
run "$PKMCAL" import --help
if [ "$STATUS" -eq 0 ] && grep -q -- "--map" "$OUT"; then pass "import --help"; else
  fail "import --help" "status $STATUS"; fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
