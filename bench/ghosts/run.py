#!/usr/bin/python3
"""Ghost benchmark (issue 9): what the solver's own ghosts and lists save fluidray's preprocessing.

Runs build/bin/fluidray-mock-solver under mpirun at 1, 2 and 3 ranks (RANKS), every variant
REPEAT times interleaved (A B C D A B C D ...), so that their ratios are measured under the same
machine load:

  own_halo        (a) --no-ghost-ids: no owners passed, fluidray builds its own 3 h halo
  ghosts_2h       (b) the solver's ghosts at its own reach (2 h = 1.28 h_vis, the default),
                      fluidray tops them up with the missing shell
  wide            (c) --ghost-width auto: ghosts as wide as fluidray_ghost_width_needed asks
  wide_no_lists   (c) without the solver's lists (--no-neighbours)

At one rank there are no ghosts, so the four collapse into two: `lists` and `no_lists`, the
reference every rank count is held against. Per run: preprocess_s (stats.jsonl, rank 0's
`preprocess_s.total` and its stages; median over the frames after step 0), the bytes all ranks
sent for the halo per frame (`halo.bytes`: particles, indices, refresh) when the stats line has
them, else only `halo_particles` (the copies fluidray's halo holds; `halo.solver_ghosts` of them
the solver's), and every frame compared with the one-rank `lists` frame of the same
round (tests/mock_compare, tolerance 0). Ratios: (a) over each variant (how many times faster
than fluidray's own halo; the issue's goal: (c) >= 1.5 at 3 ranks on 500 k particles) and each
variant over one rank with lists. Every run asks for --distribution halo (fluidray's auto
may preprocess a small frame at rank 0). Writes bench/results/ghosts.json with the machine facts and
each run's wall and CPU seconds.

Usage: bench/ghosts/run.py [BUILD_DIR]; env PARTICLES=500000 STEPS=1 EVERY=1 WIDTH=160
HEIGHT=90 RANKS="1 2 3" REPEAT=2 OUT (default bench/results/ghosts.json).
"""
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from machine import children_cpu_s, load_average, machine_facts, write_result  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ARGS = {"own_halo": ["--no-ghost-ids"], "ghosts_2h": [], "wide": ["--ghost-width", "auto"],
        "wide_no_lists": ["--ghost-width", "auto", "--no-neighbours"],
        "lists": [], "no_lists": ["--no-neighbours"]}
MULTI = ["own_halo", "ghosts_2h", "wide", "wide_no_lists"]
SINGLE = ["lists", "no_lists"]
DONE = re.compile(r"done, (\d+) steps.*mean solver step ([0-9.]+) s.*, (\d+) visualisation "
                  r"failure")
LAYER = re.compile(r"ghost layer ([0-9.e+-]+) m = ([0-9.e+-]+) h_vis")
DIFF = re.compile(r"^(frame_\d+\.png): max channel difference (\d+)/255, (\d+) channels differ",
                  re.M)


def variants(ranks):
    return SINGLE if ranks == 1 else MULTI


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def ratio(a, b):
    return a / b if a is not None and b else None


def compare(build, reference, out):
    """Largest channel difference of any frame against the reference run, and the channels
    that differ; None when the frames could not be compared."""
    p = subprocess.run([os.path.join(build, "tests", "mock_compare"), reference, out, "0"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    found = DIFF.findall(p.stdout)
    if not found:
        sys.stderr.write(p.stdout)
        return None
    return {"max_channel_difference": max(int(d) for _, d, _ in found),
            "channels_differing": sum(int(c) for _, _, c in found), "frames": len(found)}


def run_once(build, variant, ranks, args, work, tag):
    out = os.path.join(work, f"{variant}_np{ranks}_{tag}")
    os.makedirs(out, exist_ok=True)
    threads = max(1, (os.cpu_count() or 1) // ranks)
    cmd = ["mpirun", "--oversubscribe", "--allow-run-as-root", "-np", str(ranks),
           os.path.join(build, "bin", "fluidray-mock-solver"),
           "--particles", str(args["particles"]), "--steps", str(args["steps"]),
           "--every", str(args["every"]), "--width", str(args["width"]),
           "--height", str(args["height"]), "--threads", str(threads), "--quiet",
           "--distribution", "halo", "--out", out] + ARGS[variant]
    print(f"ghosts: {variant}, {ranks} rank(s)", file=sys.stderr)
    c0, w0 = children_cpu_s(), time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall, cpu = time.monotonic() - w0, children_cpu_s() - c0
    done = DONE.search(p.stdout)
    if p.returncode != 0 or not done or done.group(3) != "0":
        sys.stderr.write(p.stdout)
        sys.exit(f"ghosts: {variant} at {ranks} rank(s) failed (exit {p.returncode})")
    with open(os.path.join(out, "stats.jsonl")) as f:
        lines = [json.loads(x) for x in f if x.strip()]
    later = [x for x in lines if x["step"] > 0] or lines  # step 0 also builds the first lists
    layer = LAYER.search(p.stdout)
    halo = [x["halo"] for x in later if isinstance(x.get("halo"), dict)]
    bytes_keys = sorted({k for h in halo for k in h.get("bytes", {})})
    per_bytes = {k: median([h["bytes"].get(k) for h in halo]) for k in bytes_keys}
    stages = sorted({k for x in later for k in x["preprocess_s"]})
    return {
        "out": out, "wall_s": wall, "cpu_s": cpu, "threads_per_rank": threads,
        "frames": len(lines), "frames_measured": len(later),
        "preprocess_s": median([x["preprocess_s"]["total"] for x in later]),
        "preprocess_stages_s": {k: median([x["preprocess_s"].get(k) for x in later])
                                for k in stages if k != "total"},
        "render_s": median([x["render_s"] for x in later]),
        "halo_particles": median([x.get("halo_particles") for x in later]),
        "solver_ghosts": median([h.get("solver_ghosts") for h in halo]),
        "solver_rows": halo[0].get("solver_rows") if halo else None,
        "bytes": per_bytes,
        "bytes_total": sum(per_bytes.values()) if per_bytes else None,
        "distribution": later[0].get("distribution"),
        "neighbours_from_solver": later[0].get("neighbours_from_solver"),
        "particles": later[0].get("particles"),
        "ghost_layer_h_vis": float(layer.group(2)) if layer else None,
        "solver_step_s_mean": float(done.group(2)),
    }


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
    for name in ["bin/fluidray-mock-solver", "tests/mock_compare"]:
        if not os.access(os.path.join(build, name), os.X_OK):
            sys.exit(f"ghosts: {build}/{name} not built")
    env = os.environ.get
    args = {"particles": int(env("PARTICLES", 500000)), "steps": int(env("STEPS", 1)),
            "every": int(env("EVERY", 1)), "width": int(env("WIDTH", 160)),
            "height": int(env("HEIGHT", 90))}
    ranks = [int(x) for x in env("RANKS", "1 2 3").split()]
    if 1 not in ranks:
        sys.exit("ghosts: RANKS must include 1 (the reference image and times)")
    repeat = max(1, int(env("REPEAT", 2)))
    dest = env("OUT", os.path.join(ROOT, "bench", "results", "ghosts.json"))
    load_start, started = load_average(), time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    w0, c0 = time.monotonic(), children_cpu_s()
    runs = {(v, r): [] for r in ranks for v in variants(r)}
    with tempfile.TemporaryDirectory() as work:
        for k in range(repeat):
            order = [1] + [r for r in ranks if r != 1]  # the reference first in each round
            for r in order:
                for v in variants(r):
                    runs[(v, r)].append(run_once(build, v, r, args, work, k))
            reference = runs[("lists", 1)][-1]["out"]
            for r in order:
                for v in variants(r):
                    x = runs[(v, r)][-1]
                    x["image_vs_1_rank"] = compare(build, reference, x["out"])
            for x in (y for v in runs.values() for y in v):
                x.pop("out", None)

    results = []
    one = median([x["preprocess_s"] for x in runs[("lists", 1)]])
    for r in ranks:
        rows = {}
        for v in variants(r):
            xs = runs[(v, r)]
            rows[v] = {
                **{k: median([x[k] for x in xs])
                   for k in ["preprocess_s", "render_s", "halo_particles", "solver_ghosts",
                             "bytes_total",
                             "wall_s", "cpu_s", "solver_step_s_mean", "ghost_layer_h_vis"]},
                "distribution": xs[0]["distribution"],
                "neighbours_from_solver": xs[0]["neighbours_from_solver"],
                "solver_rows": xs[0]["solver_rows"],
                "bytes": {k: median([x["bytes"].get(k) for x in xs]) for k in xs[0]["bytes"]},
                "image_max_channel_difference": max(
                    (x["image_vs_1_rank"]["max_channel_difference"]
                     if x["image_vs_1_rank"] else 256) for x in xs),
                "repeats": xs}
        own = rows.get("own_halo", {}).get("preprocess_s")
        results.append({
            "ranks": r, "threads_per_rank": max(1, (os.cpu_count() or 1) // r),
            "variants": rows,
            "own_halo_over_variant": {v: ratio(own, rows[v]["preprocess_s"])
                                      for v in rows if own is not None},
            # Each round's own ratio too, as the spread.
            "own_halo_over_variant_per_repeat": {
                v: [ratio(a["preprocess_s"], b["preprocess_s"])
                    for a, b in zip(runs[("own_halo", r)], runs[(v, r)])]
                for v in rows if own is not None},
            "variant_over_1_rank": {v: ratio(rows[v]["preprocess_s"], one) for v in rows}})
    result = {
        "benchmark": "ghosts", **args, "repeat": repeat, "ranks": ranks,
        "variants": {"1": SINGLE, "many": MULTI},
        "variant_args": ARGS,
        "particles_actual": runs[("lists", 1)][0]["particles"],
        "mode": "opaque, tank camera, frames and stats written (--out) in every variant",
        "results": results,
        "goal": {"wide_over_own_halo_speedup_at_3_ranks": 1.5},
        "machine": machine_facts(load_start, started, w0, c0)}
    write_result(result, dest)


if __name__ == "__main__":
    main()
