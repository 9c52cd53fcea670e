#!/usr/bin/python3
"""Plots bench/results/peers.json (bench_peers): per frame, time to image against the depth p99.

One figure per frame (bench/results/peers_<frame>.png), one panel per image size: x = the depth
p99 against fluidray's reference mode (h_avg, log), y = the time to image read -> image as the
estimate for 2 idle cores (the point's CPU s / 2, log). Every pipeline is a curve: its points as
markers (hollow when more than 1 % of the pixels are hit by one image only) and its Pareto front
(no other point of the pipeline both faster and more accurate) as a line.
"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
FLOOR = 1e-6  # p99 of exactly 0 is drawn here


def curve_of(p):
    if p["pipeline"] == "direct":
        return "fluidray, culling " + ("on" if p["setting"]["culling"] else "off")
    if p["pipeline"] == "tolerance":
        return "fluidray --tolerance"
    if p["pipeline"] == "mc":
        return "MC of the same field"
    return p["producer"]


def pareto(pts):
    """The points no other point beats in both time and p99, by time."""
    front, best = [], float("inf")
    for x, y in sorted(pts, key=lambda q: (q[1], q[0])):
        if x < best:
            front.append((x, y))
            best = x
    return front


def label_of(p):
    s = p["setting"]
    if p["pipeline"] == "mc" or p.get("spacing_rel") is not None:
        return f"{p['spacing_rel']:g}"
    if p["pipeline"] == "tolerance":
        return f"{s['tolerance']:g}"
    return None


def merge(paths, out):
    """One peers.json from runs of bench_peers that measured other sizes (each run's machine
    facts kept under machine.runs; the first run's at the top, with the workers' CPU summed)."""
    runs = []
    for p in paths:
        with open(p) as fh:
            runs.append(json.load(fh))
    machines = [r["machine"] for r in runs]
    j = runs[0]
    frames = {F["frame"]: F for F in j["frames"]}
    for r in runs[1:]:
        for F in r["frames"]:
            if F["frame"] in frames:
                frames[F["frame"]]["sizes"] += F["sizes"]
            else:
                j["frames"].append(F)
                frames[F["frame"]] = F
    j["machine"] = dict(machines[0])
    j["machine"]["runs"] = machines
    j["machine"]["workers_cpu_s"] = sum(m["workers_cpu_s"] for m in machines)
    j["machine"]["benchmark_wall_s"] = max(m["benchmark_wall_s"] for m in machines)  # concurrent
    j["machine"]["load_average_end"] = machines[-1]["load_average_end"]
    with open(out, "w") as fh:
        json.dump(j, fh, indent=2)
        fh.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=os.path.join(HERE, "results", "peers.json"))
    ap.add_argument("--out-dir", default=os.path.join(HERE, "results"))
    ap.add_argument("--merge", nargs="+", metavar="RUN_JSON",
                    help="first write --json from these runs of bench_peers (other sizes)")
    a = ap.parse_args()
    if a.merge:
        merge(a.merge, a.json)
    with open(a.json) as fh:
        j = json.load(fh)
    styles = {}
    markers = "osD^v<>PX*"
    for F in j["frames"]:
        sizes = F["sizes"]
        fig, axes = plt.subplots(1, len(sizes), figsize=(6.5 * len(sizes), 5.2), squeeze=False)
        for ax, S in zip(axes[0], sizes):
            curves = {}
            for p in S["points"]:
                curves.setdefault(curve_of(p), []).append(p)
            for name, ps in sorted(curves.items()):
                if name not in styles:
                    styles[name] = (f"C{len(styles) % 10}", markers[len(styles) % len(markers)])
                colour, marker = styles[name]
                xy = [(max(p["error"]["p99"], FLOOR), p["time_est_s"]) for p in ps]
                for p, (x, y) in zip(ps, xy):
                    full = p["error"]["mismatch_fraction"] <= 0.01
                    ax.plot([x], [y], marker=marker, color=colour, ls="none", ms=6,
                            mfc=colour if full else "none")
                    lab = label_of(p)
                    if lab:
                        ax.annotate(lab, (x, y), fontsize=7, color=colour,
                                    xytext=(3, 3), textcoords="offset points")
                front = pareto(xy)
                ax.plot([q[0] for q in front], [q[1] for q in front], color=colour, lw=1.5,
                        marker=marker, ms=6, label=name)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("depth error p99 against the reference (h_avg)")
            ax.set_ylabel("time to image, read → image (est. idle 2-core s = CPU / 2)")
            ax.set_title(f"{F['frame']}, close view, {S['size'].replace('x', '×')}")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8, loc="best")
        fig.text(0.01, 0.005, "lines: each pipeline's Pareto front; labels: grid spacing / "
                 "particle spacing, tolerance;\nhollow: more than 1 % of the pixels hit by one "
                 "image only", fontsize=8)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        path = os.path.join(a.out_dir, f"peers_{F['frame']}.png")
        fig.savefig(path, dpi=110)
        print(path)


if __name__ == "__main__":
    main()
