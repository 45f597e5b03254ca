#!/usr/bin/env bash
# Makes docs/report-figure.svg, the README's example of a `pkmcal report` plot: the example
# data calibrated with --robust, the page made with the nominal and calibrated models'
# held-out errors, and the page's plot number N (default 9: the position error of every
# held-out row before and after calibration) saved as a standalone SVG.
#
#   bash scripts/make-report-figure.sh [PATH_TO_PKMCAL] [N]
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
P=$(cd "$(dirname "${1:-$ROOT/build/bin/pkmcal}")" && pwd)/$(basename "${1:-pkmcal}")
N=${2:-9}
D=$ROOT/examples/data
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$P" calibrate --model "$D/nominal.json" --data "$D/identify.csv" --robust --out "$T/cal.json" \
  --report "$T/r.json" >/dev/null
"$P" validate --model "$D/nominal.json" --data "$D/validate.csv" --json --rows >"$T/v0.json"
"$P" validate --model "$T/cal.json" --data "$D/validate.csv" --json --rows >"$T/v1.json"
"$P" report --report "$T/r.json" --model "$T/cal.json" --html "$T/report.html" \
  --before "$T/v0.json" --after "$T/v1.json" >/dev/null
python3 - "$T/report.html" "$N" "$ROOT/docs/report-figure.svg" <<'PYTHON'
import sys
page, n, out = open(sys.argv[1]).read(), int(sys.argv[2]), sys.argv[3]
start = -1
for _ in range(n):
    start = page.index("<svg", start + 1)
svg = page[start:page.index("</svg>", start) + len("</svg>")]
svg = svg.replace("<svg ", '<svg xmlns="http://www.w3.org/2000/svg" ', 1)
open(out, "w").write(svg + "\n")
PYTHON
echo "wrote $ROOT/docs/report-figure.svg"
