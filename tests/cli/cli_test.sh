#!/usr/bin/env bash
# The pkmcal command line against its contract (docs: interface.md, sections 1-3).
#
#   bash tests/cli/cli_test.sh PATH_TO_PKMCAL DATA_DIR [SECTION...]
#
# SECTION: csv, model, usage, kinematics, calibrate, simulate, bench (default: all of them, in
# that order), or bench-options and bench-part (parts of bench, for the sanitizer builds).
# tests/CMakeLists.txt registers one ctest entry per section, so they run in parallel; each run
# has its own temporary folder.
#
# DATA_DIR holds nominal.json, truth-model.json, identify.csv, validate.csv (pose form),
# validate_points.csv (points form) and validate_truth.csv (the validate rows without noise)
# of a 3-PRS (examples/data/make-data.sh). Every input the checks need is made from those in a
# temporary folder, removed on exit. Prints "PASS name" or "FAIL name: details" per check and
# ends with "N passed, M failed"; exits 0 iff every check passed. A helper that fails (python3,
# awk, ...) fails the test (tests/cli/lib.sh).

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=lib.sh
source "$HERE/lib.sh"

SECTIONS=(csv model usage kinematics calibrate simulate bench)
if [ $# -lt 2 ]; then
  echo "usage: bash $0 PATH_TO_PKMCAL DATA_DIR [${SECTIONS[*]}]..." >&2
  exit 2
fi
PKMCAL=$(absolute "$1")
DATA=$(cd "$2" && pwd)
shift 2
if [ $# -gt 0 ]; then SELECTED=("$@"); else SELECTED=("${SECTIONS[@]}"); fi
for s in "${SELECTED[@]}"; do
  case " ${SECTIONS[*]} bench-options bench-part " in *" $s "*) ;; *) echo "$0: unknown section '$s' (${SECTIONS[*]})" >&2; exit 2 ;; esac
done
if [ ! -x "$PKMCAL" ]; then
  echo "$0: $PKMCAL is not an executable" >&2
  exit 2
fi
for f in nominal.json truth-model.json identify.csv validate.csv validate_points.csv validate_truth.csv; do
  if [ ! -r "$DATA/$f" ]; then
    echo "$0: $DATA/$f is missing" >&2
    exit 2
  fi
done

test_setup "cli-$(IFS=-; echo "${SELECTED[*]}")"
NOMINAL=$DATA/nominal.json
TRUTH=$DATA/truth-model.json

# ---------------------------------------------------------------------------------------------
# Making CSV files. Each helper fails (and so ends the test) when the file has no header or no
# such column, rather than printing nothing.

# The line number of a CSV file's header (its first line neither blank nor a comment).
header_line() { awk '!/^[ \t\r]*(#|$)/ { print NR; found = 1; exit } END { exit !found }' "$1"; }

# field_index FILE NAME: the 1-based field number of column NAME in FILE's header.
field_index() {
  local h
  h=$(header_line "$1")
  awk -F, -v L="$h" -v name="$2" \
    'NR == L { for (i = 1; i <= NF; i++) if ($i == name) { print i; found = 1; exit } } END { exit !found }' "$1"
}

# field_column FILE LINE NAME: the 1-based character column where field NAME of line LINE starts.
field_column() {
  local k
  k=$(field_index "$1" "$3")
  awk -v L="$2" -v k="$k" \
    'NR == L { n = split($0, f, ","); c = 1; for (i = 1; i < k; i++) c += length(f[i]) + 1; print c; found = 1 } END { exit !found }' "$1"
}

# field_value FILE LINE NAME
field_value() {
  local k
  k=$(field_index "$1" "$3")
  awk -F, -v L="$2" -v k="$k" 'NR == L { print $k; found = 1 } END { exit !found }' "$1"
}

# line_length FILE LINE
line_length() { awk -v L="$2" 'NR == L { print length($0); found = 1 } END { exit !found }' "$1"; }

# set_fields FILE LINE NAME=VALUE...: FILE with the named fields of line LINE replaced, on stdout.
set_fields() {
  local file=$1 line=$2 spec program="" name value k
  shift 2
  for spec in "$@"; do
    name=${spec%%=*}
    value=${spec#*=}
    k=$(field_index "$file" "$name")
    program+="\$$k = \"$value\"; "
  done
  awk -F, -v OFS=, -v L="$line" "NR == L { $program } { print }" "$file"
}

# drop_field FILE NAME: FILE without column NAME (header and data rows), on stdout.
drop_field() {
  local h k
  h=$(header_line "$1")
  k=$(field_index "$1" "$2")
  awk -F, -v OFS=, -v H="$h" -v k="$k" \
    'NR >= H && !/^[ \t]*(#|$)/ { s = ""; for (i = 1; i <= NF; i++) if (i != k) s = s (s == "" ? "" : OFS) $i; print s; next } { print }' "$1"
}

# append_column FILE NAME VALUE: FILE with a column NAME (VALUE in every row) added last.
append_column() {
  local h
  h=$(header_line "$1")
  awk -v H="$h" -v name="$2" -v value="$3" \
    'NR == H { print $0 "," name; next } NR > H && !/^[ \t]*(#|$)/ { print $0 "," value; next } { print }' "$1"
}

# data_rows FILE: the number of lines of FILE that are not `#` comments ("none" if no FILE).
data_rows() {
  if [ -r "$1" ]; then awk '!/^#/ { n++ } END { print n + 0 }' "$1"; else echo none; fi
}

# Two small good files: the comment lines and header of the example data and three data rows.
# Faults go into the second data row, line $ROW.
POSE=$WORK/pose.csv
POINTS=$WORK/points.csv
HL=$(header_line "$DATA/validate.csv")
head -n $((HL + 3)) "$DATA/validate.csv" >"$POSE"
HLP=$(header_line "$DATA/validate_points.csv")
head -n $((HLP + 3)) "$DATA/validate_points.csv" >"$POINTS"
ROW=$((HL + 2))
ROWP=$((HLP + 2))

# validate_fail NAME FILE PATTERN...: validating FILE on the nominal model fails with exit 1.
validate_fail() {
  local name=$1 file=$2
  shift 2
  expect_fail 1 "$name" "$@" -- "$PKMCAL" validate --model "$NOMINAL" --data "$file"
}

# validate_rows NAME FILE N: validating FILE on the nominal model succeeds with N poses
# (checked at the next check_later).
validate_rows() {
  expect_json_later "$1" "assert j['poses'] == $3, f\"poses = {j['poses']}, expected $3\"
assert j['fk_failures'] == 0, f\"fk_failures = {j['fk_failures']}\"" \
    -- "$PKMCAL" validate --model "$NOMINAL" --data "$2" --json
}

# ---------------------------------------------------------------------------------------------
section_csv() {
echo "# 1. measurement files (interface.md section 1)"
local F c n3 k

validate_rows "csv: the small pose-form file is accepted" "$POSE" 3
validate_rows "csv: the small points-form file is accepted" "$POINTS" 3

# Missing column: q2 dropped everywhere.
F=$WORK/missing_column.csv
drop_field "$POSE" q2 >"$F"
validate_fail "csv: missing column q2" "$F" "$(re "$F"):$HL:[0-9]+:" "q2"
F=$WORK/missing_column_qz.csv
drop_field "$POSE" qz >"$F"
validate_fail "csv: missing column qz" "$F" "$(re "$F"):$HL:[0-9]+:" "qz"
F=$WORK/missing_column_n3z.csv
drop_field "$POINTS" n3z >"$F"
validate_fail "csv: missing column n3z (points form)" "$F" "$(re "$F"):$HLP:[0-9]+:" "n3z"

# Unknown column: 'temp' appended.
local header_length
header_length=$(line_length "$POSE" "$HL")
F=$WORK/unknown_column.csv
append_column "$POSE" temp 20.5 >"$F"
validate_fail "csv: unknown column" "$F" "$(re "$F"):$HL:$((header_length + 2)):" "temp"
# Names are case-sensitive: 'Q1' for 'q1'.
F=$WORK/unknown_column_case.csv
sed "${HL}s/,q1,/,Q1,/" "$POSE" >"$F"
c=$(field_column "$POSE" "$HL" q1)
validate_fail "csv: column names are case-sensitive (Q1)" "$F" "$(re "$F"):$HL:$c:" "Q1"

# Duplicated column: a second q2.
F=$WORK/duplicated_column.csv
append_column "$POSE" q2 0.0 >"$F"
validate_fail "csv: duplicated column" "$F" "$(re "$F"):$HL:$((header_length + 2)):" "q2"

# One bad value in the second data row: the fault's line and column, and the column's name.
# The column may be anywhere in the field (a blank field has no first character).
bad_value() {  # bad_value NAME COLUMN VALUE
  local f start columns k
  bad_values=$((bad_values + 1))
  f=$WORK/bad_value_$bad_values.csv
  set_fields "$POSE" "$ROW" "$2=$3" >"$f"
  start=$(field_column "$f" "$ROW" "$2")
  columns=$start
  for ((k = 1; k <= ${#3}; k++)); do columns+="|$((start + k))"; done
  validate_fail "csv: $1" "$f" "$(re "$f"):$ROW:($columns):" "$2"
}
bad_values=0
bad_value "empty value (q2)" q2 ""
bad_value "blank value (q2 = two spaces)" q2 "  "
bad_value "non-numeric value (qy = abc)" qy abc
bad_value "non-numeric value (x = 0.01m, trailing unit)" x 0.01m
bad_value "non-numeric value (z = 1.2.3)" z 1.2.3
bad_value "non-finite value (q3 = nan)" q3 nan
bad_value "non-finite value (qx = inf)" qx inf
bad_value "non-finite value (y = -inf)" y -inf
bad_value "non-finite value (q1 = 1e999)" q1 1e999

# Wrong number of fields.
F=$WORK/too_few_fields.csv
sed "${ROW}s/,[^,]*\$//" "$POSE" >"$F"
validate_fail "csv: a row with too few fields" "$F" "$(re "$F"):$ROW:[0-9]+:" "!$(re "$F"):$((ROW - 1))[:]"
F=$WORK/too_many_fields.csv
sed "${ROW}s/\$/,0.5/" "$POSE" >"$F"
c=$(line_length "$POSE" "$ROW")
validate_fail "csv: a row with too many fields" "$F" "$(re "$F"):$ROW:$((c + 2)):"
F=$WORK/too_few_fields_points.csv
sed "${ROWP}s/,[^,]*,[^,]*\$//" "$POINTS" >"$F"
validate_fail "csv: a row with too few fields (points form)" "$F" "$(re "$F"):$ROWP:[0-9]+:"

# Pose form: both or neither.
F=$WORK/both_forms.csv
append_column "$POSE" m1x 1.0 >"$F"
validate_fail "csv: both pose forms" "$F" "$(re "$F"):$HL:[0-9]+:"
F=$WORK/both_forms_full.csv
tail -n +"$HL" "$POSE" >"$WORK/pose_rows.csv"
tail -n +"$HLP" "$POINTS" | cut -d, -f5- >"$WORK/points_rows.csv"
paste -d, "$WORK/pose_rows.csv" "$WORK/points_rows.csv" >"$F"
validate_fail "csv: both pose forms (all columns of both)" "$F" "$(re "$F"):1:[0-9]+:"
F=$WORK/neither_form.csv
awk -F, -v OFS=, -v H="$HL" 'NR >= H { $0 = $1 OFS $2 OFS $3 OFS $4 } { print }' "$POSE" >"$F"
validate_fail "csv: neither pose form" "$F" "$(re "$F"):$HL:[0-9]+:"

# Bad quaternions.
F=$WORK/quaternion_zero.csv
set_fields "$POSE" "$ROW" qw=0 qx=0 qy=0 qz=0 >"$F"
validate_fail "csv: bad quaternion (0,0,0,0)" "$F" "$(re "$F"):$ROW:[0-9]+:" "quaternion"
F=$WORK/quaternion_two.csv
set_fields "$POSE" "$ROW" qw=2 qx=0 qy=0 qz=0 >"$F"
validate_fail "csv: bad quaternion (2,0,0,0)" "$F" "$(re "$F"):$ROW:[0-9]+:" "quaternion"

# scale_quaternion FACTOR: $POSE with the second row's quaternion scaled by FACTOR, on stdout.
scale_quaternion() {
  local args=() c v s
  for c in qw qx qy qz; do
    v=$(field_value "$POSE" "$ROW" "$c")
    s=$(awk -v v="$v" -v s="$1" 'BEGIN { if (v == "") exit 1; printf "%.17g", v * s }')
    args+=("$c=$s")
  done
  set_fields "$POSE" "$ROW" "${args[@]}"
}
F=$WORK/quaternion_off_2e-3.csv
scale_quaternion 1.002 >"$F"
validate_fail "csv: bad quaternion (norm 1.002)" "$F" "$(re "$F"):$ROW:[0-9]+:" "quaternion"
F=$WORK/quaternion_off_5e-4.csv
scale_quaternion 1.0005 >"$F"
validate_rows "csv: quaternion with norm 1.0005 accepted" "$F" 3
F=$WORK/quaternion_off_-5e-4.csv
scale_quaternion 0.9995 >"$F"
validate_rows "csv: quaternion with norm 0.9995 accepted" "$F" 3

# Degenerate reflector triangles (points form).
local m1x m1y m1z a b
m1x=$(field_value "$POINTS" "$ROWP" m1x)
m1y=$(field_value "$POINTS" "$ROWP" m1y)
m1z=$(field_value "$POINTS" "$ROWP" m1z)
F=$WORK/coincident_platform.csv
set_fields "$POINTS" "$ROWP" "m2x=$m1x" "m2y=$m1y" "m2z=$m1z" >"$F"
validate_fail "csv: degenerate platform triangle (M2 = M1)" "$F" "$(re "$F"):$ROWP:[0-9]+:" \
  "platform|[Mm]1|[Mm]2" "degenerate|coincident|collinear"
F=$WORK/collinear_base.csv
n3=()
for c in x y z; do
  a=$(field_value "$POINTS" "$ROWP" "n1$c")
  b=$(field_value "$POINTS" "$ROWP" "n2$c")
  k=$(awk -v a="$a" -v b="$b" 'BEGIN { if (a == "" || b == "") exit 1; printf "%.17g", 2 * b - a }')
  n3+=("n3$c=$k")
done
set_fields "$POINTS" "$ROWP" "${n3[@]}" >"$F"
validate_fail "csv: collinear base triangle (N3 = 2 N2 - N1)" "$F" "$(re "$F"):$ROWP:[0-9]+:" \
  "base|[Nn]1|[Nn]3" "degenerate|coincident|collinear"

# No data rows.
F=$WORK/header_only.csv
head -n "$HL" "$POSE" >"$F"
validate_fail "csv: header only, no data rows" "$F" "$(re "$F"): " "!$(re "$F"):[0-9]"
F=$WORK/header_and_comments.csv
{ head -n "$HL" "$POSE"; printf '# only a comment\n\n   \n'; } >"$F"
validate_fail "csv: header, comments and blank lines, no data rows" "$F" "$(re "$F"): " \
  "!$(re "$F"):[0-9]"
F=$WORK/empty.csv
: >"$F"
validate_fail "csv: empty file" "$F" "$(re "$F"): " "!$(re "$F"):[0-9]"

# Accepted: comments, blank lines, CRLF, column order, no id, no final newline.
F=$WORK/comments_and_blanks.csv
awk -v H="$HL" '{ print } NR == H + 1 { print ""; print "   # an indented comment, with commas,"; print " \t "; print "#"; }
  END { print "# a last comment"; print "" }' "$POSE" | sed '1i\
\
# a first comment' >"$F"
validate_rows "csv: comment lines and blank lines accepted" "$F" 3
F=$WORK/crlf.csv
sed 's/$/\r/' "$POSE" >"$F"
validate_rows "csv: CRLF line ends accepted (pose form)" "$F" 3
F=$WORK/crlf_points.csv
sed 's/$/\r/' "$POINTS" >"$F"
validate_rows "csv: CRLF line ends accepted (points form)" "$F" 3
F=$WORK/crlf_comments.csv
sed 's/$/\r/' "$WORK/comments_and_blanks.csv" >"$F"
validate_rows "csv: CRLF with comment and blank lines accepted" "$F" 3
F=$WORK/crlf_bad_value.csv
set_fields "$POSE" "$ROW" "qy=abc" | sed 's/$/\r/' >"$F"
c=$(field_column "$POSE" "$ROW" qy)
validate_fail "csv: CRLF file, non-numeric value reported at its line and column" "$F" \
  "$(re "$F"):$ROW:$c:" "qy"
F=$WORK/no_final_newline.csv
printf '%s' "$(cat "$POSE")" >"$F"
validate_rows "csv: no newline after the last row accepted" "$F" 3
F=$WORK/no_id.csv
drop_field "$POSE" id >"$F"
validate_rows "csv: without the optional id column accepted" "$F" 3
F=$WORK/reversed_columns.csv
awk -F, -v OFS=, -v H="$HL" 'NR >= H { s = $NF; for (i = NF - 1; i >= 1; i--) s = s OFS $i; $0 = s } { print }' "$POSE" >"$F"
expect_ok "csv: validate the small file" -- "$PKMCAL" validate --model "$NOMINAL" --data "$POSE" --json &&
  save_json small
expect_json "csv: column order is free (reversed columns, same errors)" "
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    for s in ('mean', 'max'):
        near(j[key][s], saved['small'][key][s], 1e-15, key + '.' + s)" \
  -- "$PKMCAL" validate --model "$NOMINAL" --data "$F" --json
F=$WORK/does_not_exist.csv
validate_fail "csv: nonexistent data file" "$F" "$(re "$F")"
check_later
}

# ---------------------------------------------------------------------------------------------
section_model() {
echo "# 2. model files (interface.md section 2)"
local M l

# edit_json IN OUT PYTHON [IN OUT PYTHON]...: each OUT = its IN's JSON `m` after the python
# statements, indented by 2 (one python process for all).
edit_json() {
  py - "$@" <<'PYTHON'
import json, sys
args = sys.argv[1:]
assert args and len(args) % 3 == 0, args
for source, target, code in zip(args[0::3], args[1::3], args[2::3]):
    m = json.load(open(source))
    exec(code)
    with open(target, "w") as f:
        json.dump(m, f, indent=2)
        f.write("\n")
PYTHON
}
# line_of FILE TEXT [N]: the number of the N-th (default first) line of FILE holding TEXT.
line_of() {
  awk -v text="$2" -v n="${3:-1}" 'index($0, text) && ++seen == n { print NR; found = 1; exit } END { exit !found }' "$1"
}

fk_fail() {  # fk_fail STATUS NAME MODEL PATTERN...
  local want=$1 name=$2 model=$3
  shift 3
  expect_fail "$want" "$name" "$@" -- "$PKMCAL" fk --model "$model" --q 0,0,0
}

# The edited model files, made at once.
edit_json \
  "$NOMINAL" "$WORK/no_mechanism.json" 'del m["mechanism"]' \
  "$NOMINAL" "$WORK/unknown_mechanism.json" 'm["mechanism"] = "4-PRS"' \
  "$NOMINAL" "$WORK/no_nominal.json" 'del m["nominal"]' \
  "$NOMINAL" "$WORK/no_base_radius.json" 'del m["nominal"]["base_radius"]' \
  "$NOMINAL" "$WORK/no_home_height.json" 'del m["nominal"]["home_height"]' \
  "$NOMINAL" "$WORK/negative_base_radius.json" 'm["nominal"]["base_radius"] = -0.314' \
  "$NOMINAL" "$WORK/string_base_radius.json" 'm["nominal"]["base_radius"] = "0.314"' \
  "$TRUTH" "$WORK/two_limbs.json" 'm["identified"]["limbs"].pop()' \
  "$TRUTH" "$WORK/non_unit_n.json" 'm["identified"]["limbs"][1]["n"] = [0.0, 2.0, 0.0]' \
  "$TRUTH" "$WORK/no_limb_l.json" 'del m["identified"]["limbs"][2]["l"]'

expect_ok "model: nominal.json is read" -- "$PKMCAL" fk --model "$NOMINAL" --q 0,0,0
expect_ok "model: truth-model.json (with identified) is read" -- "$PKMCAL" fk --model "$TRUTH" --q 0,0,0

M=$WORK/syntax.json
sed 's/\("base_radius": *\)[0-9.]*/\10.3.14/' "$NOMINAL" >"$M"
l=$(line_of "$M" base_radius)
fk_fail 1 "model: invalid JSON syntax" "$M" "$(re "$M"):$l:[0-9]+:"
M=$WORK/truncated.json
head -c 40 "$NOMINAL" >"$M"
fk_fail 1 "model: truncated JSON" "$M" "$(re "$M"):[0-9]+:[0-9]+:"
M=$WORK/no_mechanism.json
fk_fail 1 "model: missing \"mechanism\"" "$M" "$(re "$M")" "mechanism"
M=$WORK/unknown_mechanism.json
fk_fail 2 "model: unknown mechanism (exit 2, lists 3-PRS)" "$M" "$(re "$M")" "4-PRS" "3-PRS"
M=$WORK/no_nominal.json
fk_fail 1 "model: missing \"nominal\"" "$M" "$(re "$M")" "nominal"
M=$WORK/no_base_radius.json
fk_fail 1 "model: missing nominal.base_radius" "$M" "$(re "$M"):[0-9]+:[0-9]+:" "nominal.{0,20}base_radius"
M=$WORK/no_home_height.json
fk_fail 1 "model: missing nominal.home_height" "$M" "$(re "$M"):[0-9]+:[0-9]+:" "nominal.{0,20}home_height"
M=$WORK/negative_base_radius.json
l=$(line_of "$M" base_radius)
fk_fail 1 "model: negative base_radius" "$M" "$(re "$M"):$l:[0-9]+:" "nominal\.base_radius"
M=$WORK/string_base_radius.json
l=$(line_of "$M" base_radius)
fk_fail 1 "model: base_radius a string" "$M" "$(re "$M"):$l:[0-9]+:" "nominal\.base_radius"
M=$WORK/two_limbs.json
fk_fail 1 "model: identified with 2 limbs" "$M" "$(re "$M"):[0-9]+:[0-9]+:" "identified\.limbs"
M=$WORK/non_unit_n.json
l=$(line_of "$M" '"n":' 2)
fk_fail 1 "model: non-unit identified.limbs[2].n" "$M" \
  "$(re "$M"):$l:[0-9]+:" "identified\.limbs\[2\]\.n([^a-z_]|$)"
M=$WORK/no_limb_l.json
fk_fail 1 "model: missing identified.limbs[3].l" "$M" "$(re "$M"):[0-9]+:[0-9]+:" \
  "identified\.limbs\[3\].{0,20}([^a-z_]|^)l([^a-z_]|$)"
M=$WORK/does_not_exist.json
fk_fail 1 "model: nonexistent model file" "$M" "$(re "$M")"
}

# ---------------------------------------------------------------------------------------------
section_usage() {
echo "# 3. command line (interface.md section 3)"

usage_fail() {  # usage_fail NAME PATTERN... -- ARGS...
  local name=$1
  shift
  local patterns=()
  while [ "$1" != "--" ]; do
    patterns+=("$1")
    shift
  done
  shift
  expect_fail 2 "usage: $name" "${patterns[@]}" -- "$PKMCAL" "$@"
}
usage_fail "no command" --
usage_fail "unknown command" "frobnicate" -- frobnicate --model "$NOMINAL"
usage_fail "unknown option (fk)" "--frobnicate" -- fk --model "$NOMINAL" --q 0,0,0 --frobnicate
usage_fail "unknown option (validate)" "--frobnicate" -- \
  validate --model "$NOMINAL" --data "$POSE" --frobnicate
usage_fail "unknown option before the command" "--frobnicate" -- \
  --frobnicate fk --model "$NOMINAL" --q 0,0,0
usage_fail "stray argument" "stray" -- fk --model "$NOMINAL" --q 0,0,0 stray
usage_fail "missing --model (fk)" "--model" -- fk --q 0,0,0
usage_fail "missing --model (ik)" "--model" -- ik --abz 0,0,0.8
usage_fail "missing --model (validate)" "--model" -- validate --data "$POSE"
usage_fail "missing --data (validate)" "--data" -- validate --model "$NOMINAL"
usage_fail "--model without its value" "--model" -- fk --q 0,0,0 --model
usage_fail "missing --q (fk)" "--q" -- fk --model "$NOMINAL"
usage_fail "fk with 2 --q values" "--q" -- fk --model "$NOMINAL" --q 0,0
usage_fail "fk with 4 --q values" "--q" -- fk --model "$NOMINAL" --q 0,0,0,0
usage_fail "fk with a non-numeric --q value" "--q" -- fk --model "$NOMINAL" --q 0,a,0
usage_fail "ik with both --pose and --abz" "--pose" "--abz" -- \
  ik --model "$NOMINAL" --pose 0,0,0.8,1,0,0,0 --abz 0,0,0.8
usage_fail "ik with neither --pose nor --abz" "--pose" "--abz" -- ik --model "$NOMINAL"
usage_fail "ik with 2 --abz values" "--abz" -- ik --model "$NOMINAL" --abz 0,0

# --help: every command, and the program itself. The program's own --help lists the
# subcommands; a failure of it is one of the checks below (the "" entry), not a helper's.
local commands c name
run "$PKMCAL" --help
commands="validate fk ik $(awk '/^Subcommands:/ { on = 1; next } on && /^  [a-z]/ { print $1 } on && /^[^ ]/ { on = 0 }' "$OUT")"
commands=$(printf '%s\n' $commands | awk '!seen[$0]++' | tr '\n' ' ')
for c in "" $commands; do
  run "$PKMCAL" $c --help
  name="help: pkmcal ${c:+$c }--help"
  if [ "$STATUS" -ne 0 ]; then
    fail "$name" "exit status $STATUS; stderr: $(stderr_text)"
  elif [ ! -s "$OUT" ]; then
    fail "$name" "nothing on stdout; stderr: $(stderr_text)"
  elif [ -s "$ERR" ]; then
    fail "$name" "stderr not empty: $(stderr_text)"
  elif [ -n "$c" ] && ! grep -q -- "--model\|--out\|OPTIONS\|Options" "$OUT"; then
    fail "$name" "no options listed: $(head -c 300 "$OUT" | tr '\n' '|')"
  else
    pass "$name"
  fi
done
}

# ---------------------------------------------------------------------------------------------
section_kinematics() {
echo "# 4. kinematics and validation"

# Python: alpha, beta, gamma of R = Rot(u,a) Rot(v,b) Rot(w,g) from a quaternion (w,x,y,z).
local ABG='
def rotation(q):
    w, x, y, z = q
    return [[1 - 2*(y*y + z*z), 2*(x*y - w*z), 2*(x*z + w*y)],
            [2*(x*y + w*z), 1 - 2*(x*x + z*z), 2*(y*z - w*x)],
            [2*(x*z - w*y), 2*(y*z + w*x), 1 - 2*(x*x + y*y)]]
def abg(q):
    R = rotation(q)
    return [math.atan2(-R[1][2], R[2][2]), math.asin(max(-1.0, min(1.0, R[0][2]))),
            math.atan2(-R[0][1], R[0][0])]
'

expect_json "fk: nominal at q = 0,0,0 (z = 0.801198563446)" "
assert j['converged'] is True, 'converged is not true'
near(j['position'], [0.0, 0.0, 0.801198563446], 1e-9, 'position')
near(j['quaternion'], [1.0, 0.0, 0.0, 0.0], 1e-9, 'quaternion')
assert isinstance(j['iterations'], int), 'iterations is not an integer'" \
  -- "$PKMCAL" fk --model "$NOMINAL" --q 0,0,0 --json

local QREF=0.075,-0.075,0.015
expect_json "fk: nominal at q = $QREF (contract's reference pose)" "
assert j['converged'] is True, 'converged is not true'
near(j['position'], [-0.002021222904, -0.010432653436, 0.803422397918], 1e-9, 'position')
near(j['quaternion'], [0.973070794591, -0.146675005014, -0.177819210484, 0.0], 1e-9, 'quaternion')" \
  -- "$PKMCAL" fk --model "$NOMINAL" --q "$QREF" --json && save_json fk_ref

expect_ok "fk: readable output" -- "$PKMCAL" fk --model "$NOMINAL" --q "$QREF"

# ik --abz, then fk at its inputs: the same alpha, beta, z. The inputs are read from ik's
# output by json_value, which fails the test if they are missing (the ik check failed).
local ABZ=0.05,-0.03,0.79 Q
expect_json "ik --abz $ABZ --json gives 3 inputs" "
assert isinstance(j['q'], list) and len(j['q']) == 3, f'q = {j.get(\"q\")!r}'" \
  -- "$PKMCAL" ik --model "$NOMINAL" --abz "$ABZ" --json && save_json ik_abz
Q=$(json_value "$WORK/ik_abz.saved.json" "j['q']")
expect_json "ik --abz then fk: round trip to alpha, beta, z = $ABZ" "$ABG
assert j['converged'] is True, 'converged is not true'
a, b, g = abg(j['quaternion'])
near([a, b, j['position'][2]], [$ABZ], 1e-9, 'alpha, beta, z')
ik = saved['ik_abz']
if 'position' in ik: near(j['position'], ik['position'], 1e-9, 'position vs ik')
if 'quaternion' in ik: near(j['quaternion'], ik['quaternion'], 1e-9, 'quaternion vs ik')" \
  -- "$PKMCAL" fk --model "$NOMINAL" --q "$Q" --json
# The same round trip on the identified (truth) model.
local QT=missing
run "$PKMCAL" ik --model "$TRUTH" --abz "$ABZ" --json
if [ "$STATUS" -eq 0 ]; then QT=$(json_value "$OUT" "j['q']"); fi
expect_json "ik --abz then fk: round trip on the identified (truth) model" "$ABG
a, b, g = abg(j['quaternion'])
near([a, b, j['position'][2]], [$ABZ], 1e-9, 'alpha, beta, z')" \
  -- "$PKMCAL" fk --model "$TRUTH" --q "$QT" --json

# ik --pose on fk's pose gives back the inputs; with gamma off by 1e-3 rad it is refused.
local POSE_REF POSE_GAMMA POSE_X
POSE_REF=$(json_value "$WORK/fk_ref.saved.json" "j['position'] + j['quaternion']")
expect_json "ik --pose on fk's pose at q = $QREF gives back q" "
near(j['q'], [$QREF], 1e-9, 'q')" -- "$PKMCAL" ik --model "$NOMINAL" --pose "$POSE_REF" --json
POSE_GAMMA=missing
[ ! -e "$WORK/fk_ref.saved.json" ] || POSE_GAMMA=$(py -c '
import json, math, sys
j = json.load(open(sys.argv[1]))
w, x, y, z = j["quaternion"]
c, s = math.cos(0.5e-3), math.sin(0.5e-3)  # q * (cos(d/2), 0, 0, sin(d/2)): gamma + d, d = 1e-3
q = [w*c - z*s, x*c + y*s, y*c - x*s, z*c + w*s]
print(",".join(repr(v) for v in j["position"] + q))' "$WORK/fk_ref.saved.json")
expect_fail 1 "ik --pose with gamma off by 1e-3 rad is refused, naming gamma and by how much" \
  "gamma" "(0\.001|1(\.0*)?e-0*3)" \
  -- "$PKMCAL" ik --model "$NOMINAL" --pose "$POSE_GAMMA"
POSE_X=missing
[ ! -e "$WORK/fk_ref.saved.json" ] || POSE_X=$(py -c '
import json, sys
j = json.load(open(sys.argv[1]))
p = j["position"]; p[0] += 1e-4
print(",".join(repr(v) for v in p + j["quaternion"]))' "$WORK/fk_ref.saved.json")
expect_fail 1 "ik --pose with x off by 1e-4 m is refused, naming x" "([^a-z]|^)x([^a-z]|$)" \
  -- "$PKMCAL" ik --model "$NOMINAL" --pose "$POSE_X"
expect_fail 1 "ik --pose with a bad quaternion (2,0,0,0) is refused" "quaternion" \
  -- "$PKMCAL" ik --model "$NOMINAL" --pose 0,0,0.8,2,0,0,0
# The norm tolerance is the contract's 1e-3 (as in the CSV): 1.002 is refused, with its norm
# (mutant 61 of scripts/mutation-test.sh: a tolerance of 1e-1 accepted it).
expect_fail 1 "ik --pose with a quaternion of norm 1.002 is refused, naming the norm" \
  "quaternion" "1\.002" \
  -- "$PKMCAL" ik --model "$NOMINAL" --pose 0,0,0.8,1.002,0,0,0

# validate --json
local VALIDATE_KEYS="
for key in ('poses', 'fk_failures', 'position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    assert key in j, f'no key {key!r} (keys: {sorted(j)})'
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    assert isinstance(j[key], dict), f'{key} is not an object: {j[key]!r}'
    for s in ('mean', 'rms', 'max'):
        v = j[key].get(s)
        assert isinstance(v, (int, float)) and math.isfinite(v) and v >= 0, f'{key}.{s} = {v!r}'
    assert j[key]['mean'] <= j[key]['rms'] * (1 + 1e-12) and j[key]['rms'] <= j[key]['max'] * (1 + 1e-12), \
        f'{key}: not mean <= rms <= max: {j[key]}'
"
expect_json "validate --json: nominal on validate.csv: keys, poses == 108, fk_failures == 0" "$VALIDATE_KEYS
assert j['poses'] == 108, f\"poses = {j['poses']}, expected 108\"
assert j['fk_failures'] == 0, f\"fk_failures = {j['fk_failures']}\"" \
  -- "$PKMCAL" validate --model "$NOMINAL" --data "$DATA/validate.csv" --json && save_json val_pose
expect_json "validate --json: nominal on validate_points.csv: same errors as on validate.csv" "$VALIDATE_KEYS
assert j['poses'] == 108, f\"poses = {j['poses']}, expected 108\"
for key in ('position_error_m', 'orientation_error_rad', 'euler_error_rad'):
    for s in ('mean', 'rms', 'max'):
        near(j[key][s], saved['val_pose'][key][s], 1e-9, key + '.' + s)" \
  -- "$PKMCAL" validate --model "$NOMINAL" --data "$DATA/validate_points.csv" --json
# The truth model's errors on validate.csv are the noise floor. The floor is computed without
# pkmcal (tests/cli/pose_floor.py): the mean distance between each row's noisy pose
# (validate.csv) and its true pose (validate_truth.csv, the same rows simulated without noise),
# and the rotation angle between them. validate must report exactly these means (1e-9 relative:
# the files' 17 digits and the truth model's FK, which converges to ~1e-12 m).
py "$HERE/pose_floor.py" "$DATA/validate.csv" "$DATA/validate_truth.csv" \
  "$DATA/validate_points.csv" 5e-6 >"$WORK/floor.saved.json"
expect_json "validate --json: truth model on validate.csv: keys, poses == 108, fk_failures == 0, errors == the independent noise floor" "$VALIDATE_KEYS
assert j['poses'] == 108, f\"poses = {j['poses']}, expected 108\"
assert j['fk_failures'] == 0, f\"fk_failures = {j['fk_failures']}\"
assert j['position_error_m']['mean'] < saved['val_pose']['position_error_m']['mean'], \
    'the truth model is no better than the nominal one'
f = saved['floor']
near(j['position_error_m']['mean'], f['realised_position_m'], 1e-9 * f['realised_position_m'] + 1e-12, 'position_error_m.mean')
near(j['orientation_error_rad']['mean'], f['realised_orientation_rad'], 1e-9 * f['realised_orientation_rad'] + 1e-12, 'orientation_error_rad.mean')" \
  -- "$PKMCAL" validate --model "$TRUTH" --data "$DATA/validate.csv" --json
# The floor itself against its expectation for 5 um of noise on each reflector coordinate (the
# make-data.sh value): a Monte Carlo at the reflectors of validate_points.csv, also without
# pkmcal. The realised floor is a mean over 108 independent rows; 4 of its standard deviations
# (from the Monte Carlo variance pooled over the rows, ~4.5% here) plus 4 of the Monte Carlo's
# own (~1%) bound a wrong noise level or frame construction. The data and the draws are fixed,
# so the check is deterministic; a correct simulator's data would fail it about once in 16000
# data sets (4 sigma, two-sided).
if message=$(json_holds "$WORK/floor.saved.json" "
tol = 4 * (j['sd_position_m'] + j['mc_sd_position_m'])
near(j['realised_position_m'], j['expected_position_m'], tol, 'realised mean position error')
tol = 4 * (j['sd_orientation_rad'] + j['mc_sd_orientation_rad'])
near(j['realised_orientation_rad'], j['expected_orientation_rad'], tol, 'realised mean orientation error')
print(f\"{j['realised_position_m']:.4e} m, expected {j['expected_position_m']:.4e} m\")" 2>&1); then
  pass "validate_truth.csv: the noise floor of validate.csv is that of 5 um noise: $message"
else
  fail "validate_truth.csv: the noise floor of validate.csv is that of 5 um noise" "$message"
fi
expect_ok "validate: readable output" -- "$PKMCAL" validate --model "$NOMINAL" --data "$DATA/validate.csv"
}

# ---------------------------------------------------------------------------------------------
section_calibrate() {
echo "# 5. calibrate"

local CAL=$WORK/cal.json REPORT=$WORK/report.json
local REPORT_KEYS="
assert j['mechanism'] == '3-PRS' and j['optimizer'] == 'gauss-newton', j
names = [s['name'] for s in j['stages']]
for s in j['stages']:
    assert [l['limb'] for l in s['limbs']] == [1, 2, 3], s['name']
    for l in s['limbs']:
        for key in ('iterations', 'termination', 'rms_history_m', 'rms_m', 'std_dev', 'singular_values', 'condition'):
            assert key in l, f'{s[\"name\"]} limb {l[\"limb\"]}: no {key}'
        assert l['termination'] == 'converged', l['termination']
        assert 1 <= l['iterations'] <= 5, l['iterations']
        assert len(l['rms_history_m']) == l['iterations'] + 1, 'rms_history_m has iterations + 1 entries'
        assert l['rms_history_m'][-1] == l['rms_m'] and l['rms_history_m'][0] > l['rms_m']
        assert all(v > 0 for v in l['singular_values']) and l['condition'] >= 1
        assert all(all(x > 0 for x in v) for v in l['std_dev'].values()), l['std_dev']
"
expect_ok "calibrate: the whole plan on identify.csv" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$CAL" --report "$REPORT"
grep -q "^note:" "$OUT" \
  && fail "calibrate: no small-data note" "$(head -c 300 "$OUT")" \
  || pass "calibrate: no small-data note"
expect_json "calibrate --report: the contract's keys, the whole plan: limb-planes, planar-linkages, limb-refinement" "$REPORT_KEYS
assert names == ['limb-planes', 'planar-linkages', 'limb-refinement'], names" -- cat "$REPORT"
expect_json "calibrate: the model records the plan that ran" "
c = j['calibration']
assert c['plan'] == 'whole' and c['refine'] == 'yes', c" -- cat "$CAL"
# Near the noise floor: below 1e-4 m (the contract's order of magnitude), and within 1.5x the
# floor of validate.csv computed without pkmcal (the truth's errors: noisy poses against
# validate_truth.csv, tests/cli/pose_floor.py). 1.5x: 108 identification rows fit 3 x 10 or so
# parameters, so the identified model's own error adds ~sqrt(p/n) of the floor in quadrature
# (~1.1x); the two steps alone are less efficient than the joint fit (docs/benchmarks.md).
py "$HERE/pose_floor.py" "$DATA/validate.csv" "$DATA/validate_truth.csv" \
  "$DATA/validate_points.csv" 5e-6 >"$WORK/floor.saved.json"
expect_json "calibrate: the identified model validates near the noise floor" "
assert j['fk_failures'] == 0
assert j['position_error_m']['mean'] < 1e-4, j['position_error_m']
floor = saved['floor']['realised_position_m']
ratio = j['position_error_m']['mean'] / floor
assert ratio <= 1.5, f'mean position error {ratio:.3f}x the noise floor {floor:.4e} m'
print(f'{ratio:.3f}x the floor')" \
  -- "$PKMCAL" validate --model "$CAL" --data "$DATA/validate.csv" --json
expect_json "calibrate: the identified model has 3 limbs in the contract's schema" "
limbs = j['identified']['limbs']
assert len(limbs) == 3
for l in limbs:
    assert sorted(l) == ['Q', 'd', 'l', 'n', 'qhat', 's'], sorted(l)
    near(sum(x * x for x in l['n']), 1.0, 1e-12, 'n.n')
assert j['nominal'] == json.load(open('$NOMINAL'))['nominal'], 'nominal changed'" -- cat "$CAL"
# --refine is accepted and changes nothing: the same model and report, byte for byte.
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$WORK/ref.json" \
  --refine --report "$WORK/ref-report.json"
if [ "$STATUS" = 0 ] && cmp -s "$CAL" "$WORK/ref.json" && cmp -s "$REPORT" "$WORK/ref-report.json"; then
  pass "calibrate --refine: the default's model and report, byte for byte"
else
  fail "calibrate --refine: the default's model and report" "exit $STATUS; $(stderr_text)"
fi
# --seed-only: the seed's two steps alone, recorded in the model.
run "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$WORK/seed.json" \
  --seed-only --report "$WORK/seed-report.json"
[ "$STATUS" = 0 ] || fail "calibrate --seed-only" "exit $STATUS; $(stderr_text)"
expect_json "calibrate --seed-only: stages limb-planes and planar-linkages" "$REPORT_KEYS
assert names == ['limb-planes', 'planar-linkages'], names" -- cat "$WORK/seed-report.json"
expect_json "calibrate --seed-only: the model records the plan that ran" "
c = j['calibration']
assert c['plan'] == 'seed-only' and c['refine'] == 'no', c" -- cat "$WORK/seed.json"
# The covariance and predict (docs/uncertainty.md).
expect_json "calibrate --report: a covariance over the plan's blocks, symmetric, positive diagonal" "
c = j['covariance']
n = len(c['parameters'])
assert n >= 30 and 'limb1.n[1]' in c['parameters'] and 'limb3.l[1]' in c['parameters'], c['parameters']
assert len(c['matrix']) == n and all(len(r) == n for r in c['matrix'])
for i in range(n):
    assert c['matrix'][i][i] > 0, c['parameters'][i]
    for k in range(n):
        near(c['matrix'][i][k], c['matrix'][k][i], 1e-12 * c['matrix'][i][i] + 1e-30, 'symmetry')" -- cat "$REPORT"
expect_json "predict: the calibrated model's predicted error at validate.csv's inputs, per row too" "
assert j['poses'] == $(data_rows "$DATA/validate.csv") - 1, j['poses']  # data_rows counts the header
p = j['position_sigma_m']
assert 0 < p['mean'] <= p['rms'] <= p['max'] < 1e-4, p
o = j['orientation_sigma_rad']
assert 0 < o['mean'] <= o['rms'] <= o['max'] < 1e-3, o
rows = j['rows']
assert len(rows) == j['poses'] and all(r['position_sigma_m'] > 0 for r in rows)
import math
near(math.sqrt(sum(r['position_sigma_m'] ** 2 for r in rows) / len(rows)), p['rms'], 1e-9 * p['rms'], 'rms of the rows')" \
  -- "$PKMCAL" predict --model "$CAL" --report "$REPORT" --data "$DATA/validate.csv" --json --rows
python3 -S -c "import json; j = json.load(open('$REPORT')); del j['covariance']; json.dump(j, open('$WORK/nocov.json', 'w'))"
expect_fail 1 "predict: a report without a covariance is refused" "nocov.json" "no covariance" -- \
  "$PKMCAL" predict --model "$CAL" --report "$WORK/nocov.json" --data "$DATA/validate.csv"
python3 -S -c "import json; j = json.load(open('$REPORT')); j['covariance']['parameters'][0] = 'limb9.n[1]'; json.dump(j, open('$WORK/badnames.json', 'w'))"
expect_fail 1 "predict: covariance names the model does not have are refused" "badnames.json" "limb9.n\\[1\\]" -- \
  "$PKMCAL" predict --model "$CAL" --report "$WORK/badnames.json" --data "$DATA/validate.csv"
printf 'id,q1,q2\nr1,0,0\n' >"$WORK/two-q.csv"
expect_fail 1 "predict: an inputs file with the wrong actuator count is refused" "two-q.csv" -- \
  "$PKMCAL" predict --model "$CAL" --report "$REPORT" --data "$WORK/two-q.csv"
local optimizer
for optimizer in levenberg-marquardt nlopt:LD_SLSQP; do
  expect_ok "calibrate --optimizer $optimizer" -- \
    "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$WORK/o.json" --optimizer "$optimizer"
done
rm -f "$WORK/none.json" "$WORK/none-report.json"
expect_fail 2 "calibrate: unknown optimizer, the valid names listed" "no-such" "gauss-newton" "levenberg-marquardt" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$DATA/identify.csv" --out "$WORK/none.json" --optimizer no-such
[ -e "$WORK/none.json" ] && fail "calibrate: unknown optimizer writes nothing" "$WORK/none.json exists" || pass "calibrate: unknown optimizer writes nothing"

head -n 7 "$DATA/identify.csv" >"$WORK/few.csv"
expect_fail 1 "calibrate: fewer rows than parameters: stage, limb and parameters named" \
  "stage 'limb-planes', limb 1" "limb1\\.n" "residuals for 6 parameters" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/few.csv" --out "$WORK/none.json" --report "$WORK/none-report.json"
[ -e "$WORK/none.json" ] || [ -e "$WORK/none-report.json" ] && fail "calibrate: degenerate data write nothing" "an output exists" || pass "calibrate: degenerate data write nothing"
# The comments, the header and the second data row ten times.
awk '/^#/ { print; next } { if (++n == 1) print; else if (n == 2) for (k = 1; k <= 10; k++) print }' \
  "$DATA/identify.csv" >"$WORK/repeated.csv"
expect_fail 1 "calibrate: one configuration repeated is refused" "limb-planes" "do not determine" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/repeated.csv" --out "$WORK/none.json"
# The header and the rows whose q2 (field 3) is that of the second data row.
awk -F, '/^#/ { next } ++n == 1 { print; next } n == 2 { q = $3 } n >= 2 && $3 == q' \
  "$DATA/identify.csv" >"$WORK/constant.csv"
[ "$(data_rows "$WORK/constant.csv")" -ge 3 ] || { fail "calibrate: constant.csv" "too few rows"; }
expect_fail 1 "calibrate: an input that never changes: stage planar-linkages, limb 2, phi" \
  "stage 'planar-linkages', limb 2" "limb2\\.phi" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/constant.csv" --out "$WORK/none.json"
cp "$DATA/identify.csv" "$WORK/id-copy.csv"
expect_fail 1 "calibrate: an output over an input is refused" "input" -- \
  "$PKMCAL" calibrate --model "$NOMINAL" --data "$WORK/id-copy.csv" --out "$WORK/id-copy.csv"
cmp -s "$DATA/identify.csv" "$WORK/id-copy.csv" && pass "calibrate: the input is left as it was" || fail "calibrate: the input is left as it was" "changed"
}

# ---------------------------------------------------------------------------------------------
section_simulate() {
echo "# 6. simulate, init"

local rows_id rows_val
run "$PKMCAL" simulate --model "$NOMINAL" --grid 3 --noise 5e-6 --seed 4 --out "$WORK/s1.csv" \
  --split-out "$WORK/s1v.csv" --perturb 1e-3 --truth-out "$WORK/s1t.json"
rows_id=$(data_rows "$WORK/s1.csv")
rows_val=$(data_rows "$WORK/s1v.csv")
[ "$STATUS" = 0 ] && [ "$rows_id" = 15 ] && [ "$rows_val" = 14 ] \
  && pass "simulate --grid 3 --split-out: 14 even and 13 odd cells (plus headers)" \
  || fail "simulate --grid 3 --split-out" "exit $STATUS, $rows_id and $rows_val lines; $(stderr_text)"
run "$PKMCAL" simulate --model "$NOMINAL" --grid 3 --noise 5e-6 --seed 4 --out "$WORK/s2.csv" \
  --split-out "$WORK/s2v.csv" --perturb 1e-3 --truth-out "$WORK/s2t.json"
[ "$STATUS" = 0 ] && cmp -s "$WORK/s1.csv" "$WORK/s2.csv" && cmp -s "$WORK/s1t.json" "$WORK/s2t.json" \
  && pass "simulate: the same seed gives the same files, bit for bit" || fail "simulate: determinism" "outputs differ"
run "$PKMCAL" simulate --model "$NOMINAL" --grid 3 --noise 5e-6 --seed 5 --out "$WORK/s3.csv" --perturb 1e-3
[ "$STATUS" = 0 ] && [ -s "$WORK/s3.csv" ] && ! cmp -s "$WORK/s1.csv" "$WORK/s3.csv" \
  && pass "simulate: another seed gives other data" || fail "simulate: another seed gives other data" "identical or missing; exit $STATUS"
run "$PKMCAL" simulate --model "$NOMINAL" --grid 4 --noise 0 --seed 6 --perturb 1e-3 --form points \
  --out "$WORK/p.csv" --truth-out "$WORK/pt.json"
[ "$STATUS" = 0 ] || fail "simulate --noise 0 --form points" "exit $STATUS; $(stderr_text)"
expect_json "simulate --noise 0 --form points: the true model reproduces the data (<= 1e-9)" "
assert j['poses'] == 64 and j['fk_failures'] == 0, j
assert j['position_error_m']['max'] <= 1e-9 and j['orientation_error_rad']['max'] <= 1e-9, j" \
  -- "$PKMCAL" validate --model "$WORK/pt.json" --data "$WORK/p.csv" --json
awk 'NR <= 3 && /m1x,m1y,m1z/ { found = 1 } END { exit !found }' "$WORK/p.csv" && pass "simulate --form points: reflector columns" || fail "simulate --form points" "no m1x column"
run "$PKMCAL" simulate --model "$NOMINAL" --grid 3 --range 0.4 --out "$WORK/far.csv"
[ "$STATUS" = 0 ] && grep -q "skipped [0-9]* unreachable" "$ERR" && grep -q "^# skipped [0-9]* unreachable" "$WORK/far.csv" \
  && pass "simulate: unreachable configurations skipped and counted (stderr and comment)" \
  || fail "simulate: unreachable configurations" "exit $STATUS; $(stderr_text)"
expect_fail 2 "simulate --form bad: usage error" "form" -- \
  "$PKMCAL" simulate --model "$NOMINAL" --form bad --out "$WORK/none.csv"

# init
expect_json "init 3-PRS: the contract's default nominal values" "
assert j['mechanism'] == '3-PRS'
assert j['nominal'] == {'base_radius': 0.314, 'platform_radius': 0.2, 'link_length': 0.514, 'home_height': 0.3}, j['nominal']" \
  -- bash -c '"$0" init 3-PRS --out "$1" && cat "$1"' "$PKMCAL" "$WORK/init.json"
expect_fail 2 "init: unknown mechanism lists the registered ones" "3-PRS" -- \
  "$PKMCAL" init 9-XYZ --out "$WORK/none.json"
}

# ---------------------------------------------------------------------------------------------
# The checks of every bench row (timings are not checked here: machines are noisy).
BENCH_ROW_KEYS="
rows = rows if rows is not None else [j]  # a one-row run is parsed as one JSON value
keys = ('method', 'optimizer', 'median_us', 'iterations', 'evaluations', 'status', 'final_rms_m',
        'position_error_mean_m', 'position_error_max_m', 'orientation_error_mean_rad', 'orientation_error_max_rad')
for r in rows:
    for k in keys:
        assert k in r, f'row {r.get(\"method\")}/{r.get(\"optimizer\")}: no {k}'
    assert isinstance(r['status'], str) and r['status'], r
    assert r['median_us'] > 0 and r['evaluations'] >= 1, r
    # The calling thread's CPU time, within the wall time around it (medians of the same runs).
    assert 0 < r['median_cpu_us'] <= 1.001 * r['median_us'] + 1, r  # (+1 us: two clocks)
    # Instructions only where the machine counts them (not in most virtual machines).
    assert 'median_instructions' not in r or r['median_instructions'] > 0, r
    if r['status'] == 'converged':
        assert r['position_error_mean_m'] < 1e-4, r
for r in rows:
    if r['optimizer'] in ('gauss-newton', 'levenberg-marquardt'):
        assert r['status'] == 'converged', r
"

# bench with its default cases: every method, every registered optimizer for the staged ones.
section_bench() {
echo "# 7. bench"
expect_json "bench --json: the contract's keys, four methods, 8 or more two-step optimizers" "$BENCH_ROW_KEYS
methods = {r['method'] for r in rows}
assert methods == {'two-step', 'two-step+refine', 'simultaneous', 'full-pose'}, methods
two_step = {r['optimizer'] for r in rows if r['method'] == 'two-step'}
assert len(two_step) >= 8, two_step
print(len(two_step))" -- \
  "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/identify.csv" --validate "$DATA/validate.csv" --json --repeat 1
section_bench-options
}

# bench-part: the sanitizer builds' bench (tests/CMakeLists.txt). Under ASan+UBSan the default
# cases take 7 minutes, nearly all in NLopt optimizers running to their evaluation limit, so
# there each entry runs one share of them: PKMCAL_BENCH_METHOD with the optimizers of
# `plugins --json` numbered PKMCAL_BENCH_PART (I/K: the I-th, I+K-th, ...), minus those named
# in PKMCAL_BENCH_SKIP, on the noise-free rows (validate_truth.csv: more optimizers converge,
# sooner, and every converged row is checked against the noisy held-out identify rows).
section_bench-part() {
local method=${PKMCAL_BENCH_METHOD:?} part=${PKMCAL_BENCH_PART:?} skip=${PKMCAL_BENCH_SKIP:-}
echo "# 7. bench, $method, optimizers $part${skip:+ but $skip}"
run "$PKMCAL" plugins --json
local names
if [ "$STATUS" -ne 0 ] || ! names=$(py - "$OUT" "$method" "$part" "$skip" <<'PYTHON'
import json, sys
optimizers = json.load(open(sys.argv[1]))['optimizers']
assert len(optimizers) >= 8, optimizers
assert 'gauss-newton' in optimizers and 'levenberg-marquardt' in optimizers, optimizers
i, k = (int(x) for x in sys.argv[3].split('/'))
skip = [s for s in sys.argv[4].split(',') if s]
for s in skip:
    assert s in optimizers, f'{s} (to skip) is not registered: {optimizers}'
staged = sys.argv[2] in ('two-step', 'two-step+refine')
names = optimizers if staged else ['gauss-newton', 'levenberg-marquardt']
print(' '.join(n for n in names[i::k] if n not in skip))
PYTHON
); then
  fail "bench: plugins --json lists 8 or more optimizers" "exit $STATUS; $(head -c 300 "$OUT")"
  return 0
fi
if [ -z "$names" ]; then
  fail "bench, $method, part $part: no optimizer in this part" "check PKMCAL_BENCH_PART"
  return 0
fi
local args=() n
for n in $names; do args+=(--optimizer "$n"); done
expect_json "bench --json --method $method, optimizers $names: every row, converged ones accurate" "$BENCH_ROW_KEYS
want = {('$method', n) for n in '$names'.split()}
got = [(r['method'], r['optimizer']) for r in rows]
assert sorted(got) == sorted(want), got" -- \
  "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/validate_truth.csv" --validate "$DATA/identify.csv" \
  --json --repeat 1 --method "$method" "${args[@]}"
}

# bench's options: optimizers named, the text output, usage errors.
section_bench-options() {
echo "# 7. bench options"
expect_json "bench: NLopt's crash-prone AUGLAG family runs, each row reported" "$BENCH_ROW_KEYS
assert len(rows) == 3, rows
mma = [r for r in rows if r['optimizer'] == 'nlopt:LD_MMA'][0]
assert mma['status'] == 'converged' or 'NLOPT_' in mma['status'], mma" -- \
  "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/identify.csv" --validate "$DATA/validate.csv" --json \
  --repeat 1 --method two-step --optimizer nlopt:LD_AUGLAG --optimizer nlopt:LN_AUGLAG_EQ --optimizer nlopt:LD_MMA
# The text output says whether instructions are counted: a count in every row, or why not.
run "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/identify.csv" --validate "$DATA/validate.csv" \
  --repeat 2 --method two-step --optimizer gauss-newton
if [ "$STATUS" -eq 0 ] && grep -q "cpu \[us\]" "$OUT" &&
   { grep -q "^instructions: not counted on this machine (perf_event_open: " "$OUT" ||
     grep -Eq "^two-step +gauss-newton +[0-9.]+ +[0-9.]+ +[0-9]+ " "$OUT"; }; then
  pass "bench: text output with CPU time, and instruction counts or why there are none"
else
  fail "bench: text output with CPU time and instructions" "exit $STATUS; $(head -c 600 "$OUT")"
fi
expect_fail 2 "bench: unknown method is a usage error" "full-pose" -- \
  "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/identify.csv" --validate "$DATA/validate.csv" --method magic
expect_fail 2 "bench: unknown optimizer is a usage error" "gauss-newton" -- \
  "$PKMCAL" bench --model "$NOMINAL" --data "$DATA/identify.csv" --validate "$DATA/validate.csv" --optimizer nlopt:GN_DIRECT
}

# ---------------------------------------------------------------------------------------------
for s in "${SELECTED[@]}"; do "section_$s"; done
finish
