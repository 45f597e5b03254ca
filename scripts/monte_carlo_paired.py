#!/usr/bin/env python3
"""Paired comparison of pose plans from `pkmcal monte-carlo --json --per-draw` outputs.

    python3 scripts/monte_carlo_paired.py A.json B.json [C.json ...]

Every file must come from the same --truth, --check, --noise, --draws and --seed (the draws
are then paired: draw i of each file used the same seed). Prints, per file, the mean over
draws of each draw's RMS actual error over the check rows (position m, orientation rad) with
its standard error, and for every file after the first its paired difference from the first,
draw by draw, with the difference's standard error and the draws in which it is closer.
Draws that failed in any file are left out of every comparison (their number is printed).
"""
import json
import math
import sys


def mean_se(values):
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
    return mean, sd / math.sqrt(n)


def main(paths):
    if len(paths) < 2:
        sys.exit(__doc__)
    runs = [json.load(open(p)) for p in paths]
    seeds = [[d["seed"] for d in r["per_draw"]] for r in runs]
    if any(s != seeds[0] for s in seeds):
        sys.exit("the files' draws do not have the same seeds: not paired")
    keys = (("position", "position_actual_rms_m", 1e6, "um"),
            ("orientation", "orientation_actual_rms_rad", 1e6, "urad"))
    ok = [i for i in range(len(seeds[0]))
          if all(r["per_draw"][i][keys[0][1]] is not None for r in runs)]
    print(f"{len(ok)} paired draws ({len(seeds[0]) - len(ok)} failed in some file)")
    for name, key, scale, unit in keys:
        base = [runs[0]["per_draw"][i][key] * scale for i in ok]
        for path, run in zip(paths, runs):
            values = [run["per_draw"][i][key] * scale for i in ok]
            m, se = mean_se(values)
            line = f"{name:12} {path:28} mean of draw RMS {m:8.3f} +- {se:.3f} {unit}"
            if run is not runs[0]:
                diff = [v - b for v, b in zip(values, base)]
                dm, dse = mean_se(diff)
                closer = sum(d < 0 for d in diff)
                line += (f"   minus {paths[0]}: {dm:+.3f} +- {dse:.3f} {unit} "
                         f"({100 * dm / mean_se(base)[0]:+.1f} %), closer in {closer}/{len(ok)}")
            print(line)


if __name__ == "__main__":
    main(sys.argv[1:])
