#!/usr/bin/python3
# plot_render.py — plots of the render benchmarks: time vs error (render_error.json) and
# render time vs particle count (render_complexity.json), PNGs next to the JSON in results/.
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results")


def load(name):
    path = os.path.join(RESULTS, name)
    if not os.path.exists(path):
        print(f"plot_render: {path} missing, skipped", file=sys.stderr)
        return None
    with open(path) as f:
        return json.load(f)


def plot_error(j):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
    markers = {0.05: "o", 0.1: "s", 0.2: "^", 0.4: "D"}
    for ax, metric in zip(axes, ["median", "p99"]):
        for culling, colour in [(True, "tab:blue"), (False, "tab:red")]:
            for step, mk in markers.items():
                pts = [p for p in j["points"] if p["offset_culling"] == culling and p["step"] == step]
                pts.sort(key=lambda p: p["bisection"])
                xs = [p["render_cpu_s"] for p in pts]
                ys = [max(p[metric], 1e-7) for p in pts]
                ax.plot(xs, ys, marker=mk, color=colour, alpha=0.8,
                        label=f"step {step}, {'culling' if culling else 'no culling'}")
                for p, x, y in zip(pts, xs, ys):
                    ax.annotate(str(p["bisection"]), (x, y), fontsize=6, xytext=(2, 2),
                                textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("render CPU time [s] (both threads)")
        ax.set_ylabel(f"{metric} |depth error| / h_avg")
        ax.axhline(0.01 if metric == "median" else 0.05, color="grey", ls="--", lw=0.8)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_title(f"{metric} error vs time (labels: bisection iterations)")
    axes[1].legend(fontsize=6, loc="upper right")
    fig.suptitle(f"dam break {j['particles']} particles, {j['width']}x{j['height']}, reference: "
                 f"{j['reference_cpu_s']:.1f} s CPU", fontsize=9)
    fig.tight_layout()
    out = os.path.join(RESULTS, "render_error.png")
    fig.savefig(out, dpi=120)
    print(out)


def plot_complexity(j):
    fig, ax = plt.subplots(figsize=(6, 4))
    n = [p["particles"] for p in j["points"]]
    for mode, colour in [("opaque", "tab:blue"), ("transparent", "tab:green")]:
        ax.plot(n, [p["modes"][mode]["est_idle_2core_s"] for p in j["points"]], "o-",
                color=colour, label=f"{mode} (CPU time / 2)")
    ax.plot(n, [p["preprocess_s"] for p in j["points"]], "s--", color="grey",
            label="preprocess (wall, shared machine)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("seconds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"fixed {j['width']}x{j['height']} image, dam break refined", fontsize=9)
    fig.tight_layout()
    out = os.path.join(RESULTS, "render_complexity.png")
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    e = load("render_error.json")
    if e:
        plot_error(e)
    c = load("render_complexity.json")
    if c:
        plot_complexity(c)
