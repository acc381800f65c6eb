#!/usr/bin/env python3
"""One driving-study setting's figure: its last evaluation snapshots, mean +- standard error
over seeds of return, success, collision and out-of-road rate against environment steps,
baseline and bypass arm on each panel.

Reads the last_evaluations.csv that `unthrottle report` writes (the statistics are computed
there, in C++); this script only draws. Exits with status 3, silently, when matplotlib is
missing, so that the caller can try another interpreter and say what is wrong.
"""

import argparse
import csv
import sys

# plot_study.py beside this script imports matplotlib (exiting with 3 without it).
from plot_study import plt, save_figure

METRICS = (("return", "return"), ("success_rate", "success rate"),
           ("collision_rate", "collision rate"), ("out_of_road_rate", "out-of-road rate"))
ARMS = (("baseline", "tab:blue"), ("bypass", "tab:red"))


def read_points(path, setting):
    """{(arm, metric): [(step, mean, se), ...]} of one setting, by step."""
    points = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if row["setting"] != setting:
                continue
            points.setdefault((row["arm"], row["metric"]), []).append(
                (float(row["step"]), float(row["mean"]), float(row["se"])))
    for values in points.values():
        values.sort()
    return points


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", required=True)
    parser.add_argument("--setting", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--title", default="")
    args = parser.parse_args()

    points = read_points(args.data, args.setting)
    if not points:
        sys.exit(f"plot_drive_study.py: {args.data} has no rows of setting '{args.setting}'")

    figure, axes = plt.subplots(1, len(METRICS), figsize=(16, 4))
    for axis, (metric, label) in zip(axes, METRICS):
        for arm, color in ARMS:
            values = points.get((arm, metric))
            if not values:
                continue
            steps = [v[0] for v in values]
            mean = [v[1] for v in values]
            se = [v[2] for v in values]
            axis.errorbar(steps, mean, yerr=se, color=color, label=arm, marker="o",
                          markersize=4, capsize=3, linewidth=1)
        axis.set_xlabel("environment steps")
        axis.set_title(label)
        if metric != "return":
            axis.set_ylim(-0.02, 1.02)
        axis.grid(alpha=0.3)
        axis.legend(loc="best")
    save_figure(figure, args.title, args.out, dpi=100)


if __name__ == "__main__":
    main()
