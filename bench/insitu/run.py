#!/usr/bin/python3
"""In-situ benchmark: the mock SPH solver rendering itself through the C ABI.

Runs every variant (particle count x rank count, and on one rank the solver's neighbour lists
on and off) REPEAT times interleaved (A B C A B C ...), so that their ratios are measured under
the same machine load, and writes bench/results/insitu.json: per visualised frame the solver
step, preprocess, render and gather seconds (means over the frames after step 0), the process
CPU seconds of the whole run beside its wall time, ratios against one rank and lists on, and
the machine facts (nproc, CPU model, load average at start and end).

Usage: bench/insitu/run.sh [BUILD_DIR]; env SIZES="20000 500000" RANKS="1 2 3" LISTS="on off"
STEPS=20 EVERY=10 WIDTH=960 HEIGHT=540 MODE=opaque REPEAT=2 THREADS (per rank; default
nproc / ranks) OUT (default bench/results/insitu.json).
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from machine import children_cpu_s, cpu_model, load_average  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def env_list(name, default):
    return os.environ.get(name, default).split()


def run_once(binary, v, args, work):
    out = os.path.join(work, f"n{v['particles']}_np{v['ranks']}_{v['lists']}")
    if os.path.isdir(out):
        for f in os.listdir(out):
            os.remove(os.path.join(out, f))
    cmd = ["mpirun", "--oversubscribe", "--allow-run-as-root", "-np", str(v["ranks"]), binary,
           "--particles", str(v["particles"]), "--steps", str(args["steps"]),
           "--every", str(args["every"]), "--width", str(args["width"]),
           "--height", str(args["height"]), "--mode", args["mode"],
           "--threads", str(v["threads"]), "--quiet", "--out", out]
    if v["lists"] == "off":
        cmd.append("--no-neighbours")
    print("insitu:", " ".join(cmd[4:]), file=sys.stderr)
    c0, w0 = children_cpu_s(), time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall, cpu = time.monotonic() - w0, children_cpu_s() - c0
    if p.returncode != 0:
        sys.stderr.write(p.stdout)
        sys.exit(f"insitu: run failed with exit code {p.returncode}")
    with open(os.path.join(out, "stats.jsonl")) as f:
        lines = [json.loads(l) for l in f if l.strip()]
    if not lines:
        sys.exit(f"insitu: {out}/stats.jsonl is empty")
    later = [l for l in lines if l["step"] > 0] or lines  # step 0 has no solver step behind it

    def mean(key):
        return statistics.mean(key(l) for l in later)

    stages = {}
    for name in later[0]["preprocess_s"]:
        stages[name] = mean(lambda l: l["preprocess_s"].get(name, 0.0))
    solver = mean(lambda l: l["solver_step_s"] or 0.0)
    pre, render = stages.get("total", 0.0), mean(lambda l: l["render_s"])
    return {
        "wall_s": wall, "cpu_s": cpu, "frames": len(lines),
        "particles": lines[0]["particles"], "thick_particles": lines[-1].get("thick_particles"),
        "neighbours_from_solver": lines[-1].get("neighbours_from_solver"),
        "solver_step_s": solver, "preprocess_s": pre, "preprocess_stages_s": stages,
        "render_s": render, "gather_s": mean(lambda l: l.get("gather_s", 0.0)),
        # Cost of one visualised frame in solver steps, and the overhead at this --every.
        "frame_over_step": (pre + render) / solver if solver > 0 else None,
        "overhead_at_every": (pre + render) / (solver * args["every"]) if solver > 0 else None,
    }


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
    binary = os.path.join(build, "bin", "fluidray-mock-solver")
    if not os.access(binary, os.X_OK):
        sys.exit(f"insitu: {binary} not built")
    args = {"steps": int(os.environ.get("STEPS", 20)), "every": int(os.environ.get("EVERY", 10)),
            "width": int(os.environ.get("WIDTH", 960)),
            "height": int(os.environ.get("HEIGHT", 540)),
            "mode": os.environ.get("MODE", "opaque")}
    repeat = max(1, int(os.environ.get("REPEAT", 2)))
    dest = os.environ.get("OUT", os.path.join(ROOT, "bench", "results", "insitu.json"))
    nproc = os.cpu_count() or 1
    variants = []
    for n in env_list("SIZES", "20000 500000"):
        for np_ in env_list("RANKS", "1 2 3"):
            np_ = int(np_)
            threads = int(os.environ.get("THREADS", max(1, nproc // np_)))
            # With several ranks fluidray does not use the solver's lists (docs/DISTRIBUTION.md),
            # so lists on/off is compared on one rank only.
            for lists in (env_list("LISTS", "on off") if np_ == 1 else ["on"]):
                variants.append({"particles": int(n), "ranks": np_, "threads": threads,
                                 "lists": lists, "repeats": []})
    load_start, started = load_average(), time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    w0, c0 = time.monotonic(), children_cpu_s()
    with tempfile.TemporaryDirectory() as work:
        for _ in range(repeat):
            for v in variants:
                v["repeats"].append(run_once(binary, v, args, work))

    runs = []
    for v in variants:
        best = min(v["repeats"], key=lambda r: r["wall_s"])  # least disturbed repeat
        runs.append({"requested_particles": v["particles"], "ranks": v["ranks"],
                     "threads_per_rank": v["threads"], "solver_lists": v["lists"], **best,
                     "repeats_wall_s": [r["wall_s"] for r in v["repeats"]],
                     "repeats_cpu_s": [r["cpu_s"] for r in v["repeats"]],
                     "repeats_frame_s": [r["preprocess_s"] + r["render_s"] for r in v["repeats"]]})

    def find(n, ranks, lists):
        for r in runs:
            if (r["requested_particles"], r["ranks"], r["solver_lists"]) == (n, ranks, lists):
                return r
        return None

    ratios = []
    for r in runs:
        base = find(r["requested_particles"], 1, "on")
        if base is None or base is r:
            continue
        frame = r["preprocess_s"] + r["render_s"] + r["gather_s"]
        base_frame = base["preprocess_s"] + base["render_s"] + base["gather_s"]
        ratios.append({
            "requested_particles": r["requested_particles"], "ranks": r["ranks"],
            "solver_lists": r["solver_lists"], "against": "1 rank, solver lists on",
            "preprocess": r["preprocess_s"] / base["preprocess_s"],
            "render": r["render_s"] / base["render_s"],
            "frame": frame / base_frame,
            "solver_step": r["solver_step_s"] / base["solver_step_s"],
            "wall": r["wall_s"] / base["wall_s"], "cpu": r["cpu_s"] / base["cpu_s"]})
    doc = {"benchmark": "insitu", "repeat": repeat, **args, "runs": runs, "ratios": ratios,
           "note": "per-frame figures are means over the frames after step 0 of the repeat "
                   "with the least wall time; cpu_s: user + system seconds of mpirun and all "
                   "ranks for the whole run (solver included); variants run interleaved",
           "machine": {"nproc": nproc, "cpu_model": cpu_model(), "load_average_start": load_start,
                       "load_average_end": load_average(), "started_utc": started,
                       "benchmark_wall_s": time.monotonic() - w0,
                       "benchmark_cpu_s": children_cpu_s() - c0}}
    text = json.dumps(doc, indent=2)
    print(text)
    os.makedirs(os.path.dirname(os.path.abspath(dest)), exist_ok=True)
    with open(dest, "w") as f:
        f.write(text + "\n")


if __name__ == "__main__":
    main()
