#!/usr/bin/env python3
"""One study's figure: mean +- standard error over seeds of return and of sat_frac against
environment steps, baseline and bypass arm on one plot, the uncapped reference return dotted.

Reads the series.csv that `unthrottle report` writes (the statistics are computed there, in
C++); this script only draws. Exits with status 3, silently, when matplotlib is missing, so
that the caller can try another interpreter and say what is wrong.
"""

import argparse
import csv
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(3)


def read_series(path):
    """{arm: [(step, return_mean, return_se, sat_frac_mean, sat_frac_se), ...]}, by step."""
    series = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            series.setdefault(row["arm"], []).append(
                tuple(float(row[k]) for k in ("step", "return_mean", "return_se",
                                              "sat_frac_mean", "sat_frac_se")))
    for points in series.values():
        points.sort()
    return series


def band(axis, points, mean_col, se_col, label, color):
    steps = [p[0] for p in points]
    mean = [p[mean_col] for p in points]
    se = [p[se_col] for p in points]
    axis.plot(steps, mean, color=color, label=label, marker="o", markersize=3)
    axis.fill_between(steps, [m - s for m, s in zip(mean, se)],
                      [m + s for m, s in zip(mean, se)], color=color, alpha=0.2, linewidth=0)


def save_figure(figure, title, path, dpi):
    """Titles and lays out `figure` and writes it to `path` as PNG."""
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    # Written beside the target and renamed, so a failed run never leaves half a PNG.
    temporary = path + ".tmp"
    figure.savefig(temporary, dpi=dpi, format="png")
    os.replace(temporary, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--series", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--baseline", required=True)
    parser.add_argument("--arm", required=True)
    parser.add_argument("--reference", type=float, required=True)
    parser.add_argument("--title", default="")
    args = parser.parse_args()

    series = read_series(args.series)
    for arm in (args.baseline, args.arm):
        if arm not in series:
            sys.exit(f"plot_study.py: {args.series} has no rows of arm '{arm}'")

    figure, (returns, saturation) = plt.subplots(1, 2, figsize=(11, 4.2))
    for arm, color in ((args.baseline, "tab:blue"), (args.arm, "tab:red")):
        band(returns, series[arm], 1, 2, arm, color)
        band(saturation, series[arm], 3, 4, arm, color)
    returns.axhline(args.reference, color="black", linestyle=":",
                    label=f"reference, cap 1.0 ({args.reference:.1f})")
    returns.set_xlabel("environment steps")
    returns.set_ylabel("return (minus mean steps)")
    returns.set_title("return, mean \u00b1 s.e. over seeds")
    returns.legend(loc="best")
    saturation.set_xlabel("environment steps")
    saturation.set_ylabel("sat_frac (share of |a| \u2265 0.9)")
    saturation.set_ylim(-0.02, 1.02)
    saturation.set_title("saturation, mean \u00b1 s.e. over seeds")
    saturation.legend(loc="best")
    for axis in (returns, saturation):
        axis.grid(alpha=0.3)
    save_figure(figure, args.title, args.out, dpi=110)


if __name__ == "__main__":
    main()
