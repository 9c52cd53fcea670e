#!/usr/bin/python3
"""Profile of a render (perf record) by where the time goes, for one or more builds of
bench_render_floor (opaque) or bench_render_targets (any mode), into
bench/results/render_profile.json.

Each binary runs as a worker on one thread: load the scene, build it, render the view
`--renders` times; perf records only the renders (started disabled, switched on and off through
its control FIFO). Categories: Embree's traversal (libembree3), the ellipsoid callback, the
windows' sampling and bisection (Core<float>, the packet loop), the full pass, shading and the
rest. A view is scene:zoom (opaque, bench_render_floor) or scene:zoom:mode (bench_render_targets).
Usage:
  bench/render_profile.py --build before=/tmp/old/bench_render_floor \\
                          --build after=build-x/bin/bench_render_floor
  bench/render_profile.py --build after=build-x/bin/bench_render_targets \\
      --views dam_break:0.2:ao,dam_break:0.2:transparent --out bench/results/render_profile_modes.json
Standard library only; needs perf.
"""
import argparse
import datetime
import json
import os
import re
import subprocess
import sys
import tempfile
import time

from machine import cpu_model, load_average  # bench/machine.py

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "results", "render_profile.json")

# Symbols that would belong to the model's preprocessing or the scene build (recording covers
# the renders only, so these stay out should a sample land there).
NOT_RENDER = re.compile(r"HashGrid|compute_density|smooth_positions|compute_kernels|"
                        r"symmetric_eigen|classify|connected_components|NeighbourSearch|"
                        r"preprocess|vtk|read_|Workspace|scaling|__introsort|morton|"
                        r"validate|cuckoo|CellSorted|Scene::Impl|ellipsoid_bounds|"
                        r"bounds_all|check_finite|__insertion_sort")


def category(dso, sym):
    if NOT_RENDER.search(sym):
        return None
    if "embree" in dso:
        return "Embree traversal"
    if "ellipsoid_intersect_cb" in sym:
        return "ellipsoid callback"
    if "sphere_intersect_cb" in sym or "sphere_occluded" in sym:
        return "sphere callback"
    if "culled" in sym or "first_hits" in sym or "packet_windows" in sym:
        return "culled windows: sampling, bisection, normals"
    if "walk" in sym or "full_pass" in sym or "first_hit" in sym:
        return "first_hit (single ray, full pass)"
    if "crossings" in sym:
        return "full pass: sorted walk of every crossing (transparent)"
    if "memmove" in sym:
        return "sorted event insertion (memmove)"
    if "kernel" in dso or "kallsyms" in dso:
        return "operating system"
    if re.search(r"shade|light|pow|exp|colormap", sym):
        return "shading"
    return "other (ray set-up, tiles, image)"


def profile(binary, scene, zoom, width, height, renders, mode=None):
    """perf samples of the renders only: recording starts disabled and is switched on through
    perf's control FIFO once the worker has loaded and built the scene."""
    with tempfile.TemporaryDirectory() as tmp:
        data, ctl, ack = (os.path.join(tmp, x) for x in ("perf.data", "ctl", "ack"))
        os.mkfifo(ctl)
        os.mkfifo(ack)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        perf = subprocess.Popen(["perf", "record", "-N", "-F", "999", "-D", "-1", "--control",
                                 f"fifo:{ctl},{ack}", "-o", data, "--", binary, "--worker"],
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True, env=env)
        ctl_w, ack_r = open(ctl, "w"), open(ack, "r")

        def ask(command):
            perf.stdin.write(command + "\n")
            perf.stdin.flush()
            reply = json.loads(perf.stdout.readline())
            if "error" in reply:
                sys.exit(f"render_profile: {command}: {reply['error']}")
            return reply

        def control(word):
            ctl_w.write(word + "\n")
            ctl_w.flush()
            ack_r.readline()

        ask(f"load {scene} 586000")
        if mode is None:  # bench_render_floor: the scene is built apart, the render is ours
            ask(f"build {scene} ours")
            command = f"render {scene} {zoom} {width} {height} ours"
        else:  # bench_render_targets: load builds the scene; the render names its mode
            command = f"render {scene} {zoom} {width} {height} {mode} default"
        control("enable")
        cpu = sum(ask(command)["cpu_s"] for _ in range(renders))
        control("disable")
        perf.stdin.close()
        perf.wait()
        ctl_w.close()
        ack_r.close()
        report = subprocess.run(["perf", "report", "-i", data, "--no-children", "--sort",
                                 "dso,sym", "-g", "none", "--percent-limit", "0"],
                                capture_output=True, text=True, check=True).stdout
    shares, top = {}, {}
    for line in report.splitlines():
        m = re.match(r"\s*([\d.]+)%\s+(\S+)\s+\[.\]\s+(.*)", line)
        if not m:
            continue
        p, dso, sym = float(m.group(1)), m.group(2), m.group(3).strip()
        c = category(dso, sym)
        if c is None:
            continue
        shares[c] = shares.get(c, 0.0) + p
        key = "libembree3 (no symbols)" if "embree" in dso else sym[:80]
        top[key] = top.get(key, 0.0) + p
    total = sum(shares.values())
    norm = lambda d: {k: round(100 * v / total, 1) for k, v in sorted(d.items(), key=lambda x: -x[1])}
    return {"shares_percent": norm(shares),
            "top_symbols_percent": dict(list(norm(top).items())[:8]),
            "render_cpu_s": round(cpu / renders, 3)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", action="append", required=True,
                    help="label=path of a bench_render_floor binary (repeatable)")
    ap.add_argument("--views", default="splishsplash:0.4,splishsplash:1",
                    help="scene:zoom list (default: the close and auto SPlisHSPlasH views)")
    ap.add_argument("--size", default="960x540")
    ap.add_argument("--renders", type=int, default=3)
    ap.add_argument("--out", default=OUT)
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    load_start, wall0 = load_average(), time.time()
    started = datetime.datetime.utcnow().strftime("%Y-%m-%dT%H:%M:%SZ")
    runs = []
    for view in a.views.split(","):
        scene, zoom, *mode = view.split(":")
        mode = mode[0] if mode else None
        for b in a.build:
            label, path = b.split("=", 1)
            print(f"render_profile: {label} {scene} zoom {zoom} {mode or 'opaque'}",
                  file=sys.stderr)
            runs.append({"build": label, "scene": scene, "zoom": float(zoom), "size": a.size,
                         "mode": mode or "opaque",
                         **profile(path, scene, zoom, w, h, a.renders, mode)})
    children = os.times()
    machine = {"nproc": os.cpu_count(), "omp_threads": 1, "cpu_model": cpu_model(),
               "load_average_start": load_start, "load_average_end": load_average(),
               "started_utc": started, "benchmark_wall_s": time.time() - wall0,
               "benchmark_cpu_s": children.children_user + children.children_system}
    j = {"benchmark": "render_profile", "threads": 1, "renders": a.renders, "runs": runs,
         "machine": machine}
    with open(a.out, "w") as fh:
        json.dump(j, fh, indent=2)
        fh.write("\n")
    print(json.dumps(j, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
