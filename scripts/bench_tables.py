#!/usr/bin/env python3
"""Formats `pkmcal bench --json` rows (stdin) as the markdown tables of docs/benchmarks.md.

    bench_tables.py methods TITLE    every method and optimizer on one data set
    bench_tables.py scaling          rows from several data sizes
    bench_tables.py noise            rows tagged with "noise", "floor_p", "floor_o"
    bench_tables.py ratios           the four methods, one run: speed relative to full-pose LM
    bench_tables.py small            rows tagged with "mechanism", "seed", "floor_p", "floor_o"
"""
import statistics
import json
import sys


def e(v):
    return "-" if v is None else f"{v:.3e}"


rows = [json.loads(line) for line in sys.stdin if line.strip()]
mode = sys.argv[1]
if mode == "methods":
    print(f"\n### {sys.argv[2]}\n")
    print("| method | optimizer | median time [us] | iterations | evaluations | final RMS [m] "
          "| position mean / max [m] | orientation mean / max [rad] | status |")
    print("|---|---|---:|---:|---:|---:|---|---|---|")
    for r in rows:
        print(f"| {r['method']} | {r['optimizer']} | {r['median_us']:.1f} | {r['iterations']} "
              f"| {r['evaluations']} | {e(r['final_rms_m'])} "
              f"| {e(r['position_error_mean_m'])} / {e(r['position_error_max_m'])} "
              f"| {e(r['orientation_error_mean_rad'])} / {e(r['orientation_error_max_rad'])} "
              f"| {r['status']} |")
elif mode == "scaling":
    print("\n### Scaling with the number of poses (5 um noise)\n")
    print("| identify poses | method | optimizer | median time [us] | time per pose [us] "
          "| iterations | position mean [m] | orientation mean [rad] | status |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        n = r["identify_poses"]
        print(f"| {n} | {r['method']} | {r['optimizer']} | {r['median_us']:.0f} "
              f"| {r['median_us'] / n:.2f} | {r['iterations']} | {e(r['position_error_mean_m'])} "
              f"| {e(r['orientation_error_mean_rad'])} | {r['status']} |")
elif mode == "noise":
    print("\n### Robustness to tracker noise (108 identify / 108 validate poses)\n")
    print("| noise sigma [m] | method | optimizer | median time [us] | position mean [m] (floor) "
          "| orientation mean [rad] (floor) | status |")
    print("|---:|---|---|---:|---|---|---|")
    for r in rows:
        print(f"| {r['noise']:g} | {r['method']} | {r['optimizer']} | {r['median_us']:.0f} "
              f"| {e(r['position_error_mean_m'])} ({e(r['floor_p'])}) "
              f"| {e(r['orientation_error_mean_rad'])} ({e(r['floor_o'])}) | {r['status']} |")
elif mode == "ratios":
    print("\n### Speed ratios, measured in one run (108 identify / 108 validate poses)\n")
    base = next(r for r in rows
                if r["method"] == "full-pose" and r["optimizer"] == "levenberg-marquardt")
    print(f"Median of {base['repeat']} runs each, interleaved round by round. Reference: "
          f"full-pose Levenberg-Marquardt, {base['median_us']:.0f} us, position "
          f"{e(base['position_error_mean_m'])} m, orientation "
          f"{e(base['orientation_error_mean_rad'])} rad.\n")
    print("| method | optimizer | median time [us] | full-pose LM time / this time "
          "| position vs full-pose LM | orientation vs full-pose LM |")
    print("|---|---|---:|---:|---:|---:|")
    for r in rows:
        dp = r["position_error_mean_m"] / base["position_error_mean_m"] - 1
        do = r["orientation_error_mean_rad"] / base["orientation_error_mean_rad"] - 1
        print(f"| {r['method']} | {r['optimizer']} | {r['median_us']:.0f} "
              f"| {base['median_us'] / r['median_us']:.1f}x | {100 * dp:+.1f} % | {100 * do:+.1f} % |")
elif mode == "small":
    print("\n### Small data sets: 32 identify / 32 validate poses (grid 4), 10 seeds\n")
    print("Error of the calibrated machine over the noise floor (the true machine on the same "
          "validation rows), median and worst over the seeds; Gauss-Newton.\n")
    print("| mechanism | method | position / floor, median (worst) "
          "| orientation / floor, median (worst) | median time [us] |")
    print("|---|---|---|---|---:|")
    groups = {}
    for r in rows:
        groups.setdefault((r["mechanism"], r["method"]), []).append(r)
    for (mechanism, method), rs in groups.items():
        p = [r["position_error_mean_m"] / r["floor_p"] for r in rs]
        o = [r["orientation_error_mean_rad"] / r["floor_o"] for r in rs]
        t = statistics.median(r["median_us"] for r in rs)
        print(f"| {mechanism} | {method} | {statistics.median(p):.2f} ({max(p):.2f}) "
              f"| {statistics.median(o):.2f} ({max(o):.2f}) | {t:.0f} |")
