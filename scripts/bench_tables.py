#!/usr/bin/env python3
"""Formats `pkmcal bench --json` rows (stdin) as the markdown tables of docs/benchmarks.md.

    bench_tables.py methods TITLE    every method and optimizer on one data set
    bench_tables.py scaling          rows from several data sizes
    bench_tables.py noise            rows tagged with "noise", "floor_p", "floor_o"
"""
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
