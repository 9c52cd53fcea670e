#!/usr/bin/python3
"""Figure 2 on this machine: bench_paper_table's 960x540 pictures (bench/results/figure2/, one
per scene and mode, not kept in git) as one montage, bench/results/figure2.jpg: a row per scene,
a column per mode (opaque, AO + shadows, transparent), every picture coloured by speed."""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")
MODES = [("opaque", "opaque"), ("ao", "AO + shadows"), ("transparent", "transparent")]


def main():
    with open(os.path.join(RESULTS, "paper_table.json")) as fh:
        j = json.load(fh)
    scenes = [r for r in j["scenes"] if "error" not in r]
    folder = os.path.join(RESULTS, "figure2")
    fig, axes = plt.subplots(len(scenes), len(MODES), figsize=(3.2 * len(MODES), 1.9 * len(scenes)),
                             squeeze=False)
    for i, r in enumerate(scenes):
        for k, (mode, title) in enumerate(MODES):
            ax = axes[i][k]
            path = os.path.join(folder, f"{r['scene']}_{mode}.jpg")
            if not os.path.exists(path):
                sys.exit(f"plot_paper: {path} is missing; run bench_paper_table first")
            ax.imshow(plt.imread(path))
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(title, fontsize=9)
            if k == 0:
                ax.set_ylabel(f"{r['scene']}\n{r['particles'] / 1e6:.2f} M", fontsize=8)
    fig.tight_layout(pad=0.3)
    out = os.path.join(RESULTS, "figure2.jpg")
    fig.savefig(out, dpi=150, pil_kwargs={"quality": 85})
    print(f"plot_paper: wrote {out}")


if __name__ == "__main__":
    main()
