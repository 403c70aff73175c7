"""Distribution of each method's images over the perceptual measure's bands, one panel per
parameter, one stacked bar per method (as in the paper's method comparison).

Usage: plot_bands.py bands.csv OUT_PREFIX  ->  OUT_PREFIX.png and OUT_PREFIX.svg
The CSV is written by `percal score` (columns method, parameter, band, images,
share_of_images); bands are 50-60 ... 90-100 % (share of people who see the error, 50 % =
invisible) and "undefined" (outside the study's range, or not scored), drawn in grey.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

BANDS = ["50-60", "60-70", "70-80", "80-90", "90-100", "undefined"]
# Light (invisible) to dark red (everyone sees it); grey for undefined.
COLOURS = ["#fee5d9", "#fcae91", "#fb6a4a", "#de2d26", "#a50f15", "#bdbdbd"]


def main():
    path, prefix = sys.argv[1], sys.argv[2]
    share = {}
    methods, parameters = [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            m, p = row["method"], row["parameter"]
            if m not in methods:
                methods.append(m)
            if p not in parameters:
                parameters.append(p)
            share[(m, p, row["band"])] = float(row["share_of_images"] or 0)
    fig, axes = plt.subplots(1, len(parameters), figsize=(3.2 * len(parameters), 0.55 * len(methods) + 1.6),
                             squeeze=False, sharey=True)
    for ax, parameter in zip(axes[0], parameters):
        y = list(range(len(methods)))[::-1]
        left = [0.0] * len(methods)
        for band, colour in zip(BANDS, COLOURS):
            widths = [100 * share.get((m, parameter, band), 0.0) for m in methods]
            label = band + " %" if band != "undefined" else band
            ax.barh(y, widths, left=left, color=colour, edgecolor="white", linewidth=0.5, label=label)
            left = [a + b for a, b in zip(left, widths)]
        ax.set_yticks(y)
        ax.set_yticklabels(methods)
        ax.set_xlim(0, 100)
        ax.set_title(parameter)
        ax.set_xlabel("% of images")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(BANDS), fontsize="small", frameon=False,
               title="perceptual measure (% of people choosing the ground-truth image; 50 % = the error is invisible)", title_fontsize="small")
    fig.tight_layout(rect=(0, 0.16 if len(methods) < 4 else 0.1, 1, 1))
    fig.savefig(prefix + ".png", dpi=150)
    fig.savefig(prefix + ".svg")


if __name__ == "__main__":
    main()
