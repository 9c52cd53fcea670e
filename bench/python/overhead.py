#!/usr/bin/env python3
"""The binding's overhead against fluidray-render on the same frame, measured in one run.

Each round runs the CLI on the file and the binding on the same arrays (read once by
fluidray.read_particles, as the CLI reads them), interleaved, and checks that the PNGs are
identical. The CLI's in-process pipeline time is its total_s minus read_s (the binding gets the
arrays from memory); the binding's is the wall time of fluidray.render() + Image.save(). The
rest of the binding's time, beyond the stages both report (preprocess, scene, render), is its
overhead. Prints JSON and writes it to --json (bench/results/python_overhead.json, which
docs/PYTHON.md quotes).

    .venv/bin/python bench/python/overhead.py --cli build/bin/fluidray-render
"""
import argparse
import json
import os
import resource
import subprocess
import tempfile
import time

import numpy as np

import fluidray

FRAME = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data",
                     "dambreak_splishsplash_t2.00.vtk")


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def stages(stats):
    return stats["preprocess_s"]["total"] + stats["scene_s"] + stats["render_s"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--frame", default=FRAME)
    ap.add_argument("--particle-radius", type=float, default=0.008)
    ap.add_argument("--width", type=int, default=960)
    ap.add_argument("--height", type=int, default=540)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", default=os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "results",
                                                   "python_overhead.json"))
    args = ap.parse_args()
    h = 5.0 * args.particle_radius
    arrays = fluidray.read_particles(args.frame)
    tmp = tempfile.mkdtemp()
    cli, py, py_bare = [], [], []
    load_before = os.getloadavg()[0]
    for _ in range(args.rounds):
        c0, t0 = children_cpu(), time.perf_counter()
        subprocess.run([args.cli, args.frame, "--particle-radius", str(args.particle_radius),
                        "--width", str(args.width), "--height", str(args.height), "--quiet",
                        "--out", f"{tmp}/cli.png", "--stats", f"{tmp}/cli.json"], check=True)
        wall, cpu = time.perf_counter() - t0, children_cpu() - c0
        s = json.load(open(f"{tmp}/cli.json"))
        cli.append(dict(wall_s=wall, cpu_s=cpu, total_s=s["total_s"], read_s=s["read_s"],
                        write_s=s["write_s"], pipeline_s=s["total_s"] - s["read_s"],
                        stages_s=stages(s)))

        # With the file's arrays as attributes (as the CLI keeps them), and without any.
        for rows, attributes in ((py, arrays["attributes"]), (py_bare, None)):
            c0, t0 = time.process_time(), time.perf_counter()
            image = fluidray.render(arrays["positions"], h=h, velocities=arrays["velocities"],
                                    attributes=attributes, width=args.width, height=args.height)
            t_render = time.perf_counter()
            image.save(f"{tmp}/py.png")
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            rows.append(dict(wall_s=wall, cpu_s=cpu, save_s=time.perf_counter() - t_render,
                             stages_s=stages(image.stats),
                             overhead_s=(t_render - t0) - stages(image.stats)))
            assert open(f"{tmp}/cli.png", "rb").read() == open(f"{tmp}/py.png", "rb").read()

    def median(rows, key):
        return float(np.median([r[key] for r in rows]))

    result = {
        "frame": os.path.basename(args.frame), "particles": int(len(arrays["positions"])),
        "attributes": list(arrays["attributes"]), "width": args.width, "height": args.height,
        "mode": "opaque", "rounds": args.rounds, "identical_png": True,
        "load_before": load_before, "load_after": os.getloadavg()[0],
        "cli": {k: median(cli, k) for k in cli[0]},
        "binding": {k: median(py, k) for k in py[0]},
        "binding_no_attributes": {k: median(py_bare, k) for k in py_bare[0]},
    }
    result["binding_over_cli_pipeline"] = result["binding"]["wall_s"] / result["cli"]["pipeline_s"]
    print(json.dumps(result, indent=1))
    with open(args.json, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
