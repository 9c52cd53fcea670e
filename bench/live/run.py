#!/usr/bin/python3
"""Live-service benchmark: what serving frames costs the solver, and what --async saves it.

Runs build/bin/fluidray-mock-solver under mpirun (RANKS, default "1 2"), every variant REPEAT
times interleaved (A B C ... A B C ...) so that their ratios are measured under the same load:

  none        no server (the frames are still rendered and written: --out)
  serve0      --serve, no client
  serve1      --serve, one fluidray-client watching
  serve10     --serve, ten clients watching, one of them SIGSTOPped after its first frame
  none_async  no server, --async

(a) the solver's step time (solver_step_s median over the stats lines after step 0, the done
line's mean step, and the solver's time per step with its waits in fluidray) of each served
variant as a ratio against `none`; (b) the median blocked_s of `none` (synchronous) and
`none_async` against the median preprocess + render, as ratios (the issue's target: async
blocked_s <= 0.2 x (preprocess + render)). Writes bench/results/live.json with the machine
facts (nproc, CPU model, load average at start and end) and each run's wall and CPU seconds.

Usage: bench/live/run.py [BUILD_DIR]; env PARTICLES=20000 STEPS=45 EVERY=15 WIDTH=960
HEIGHT=540 RANKS="1 2" REPEAT=3 CLIENTS=10 OUT (default bench/results/live.json).
"""
import json
import os
import re
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from machine import children_cpu_s, load_average, machine_facts, write_result  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
VARIANTS = ["none", "serve0", "serve1", "serve10", "none_async"]
DONE = re.compile(r"done, (\d+) steps.*mean solver step ([0-9.]+) s.*blocked_s median "
                  r"([0-9.]+) s.*, (\d+) frame\(s\) skipped")


def median(xs):
    return statistics.median(xs) if xs else None


def frames_seen(path):
    """Frames a client has printed so far (one 'frame ...' line each; its stdout is line
    buffered through stdbuf)."""
    try:
        with open(path) as f:
            return sum(1 for line in f if line.startswith("frame "))
    except OSError:
        return 0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_clients(client, endpoint, count, work):
    clients = []
    for i in range(count):
        log = os.path.join(work, f"client{i}.log")
        with open(log, "w") as out:
            p = subprocess.Popen(["stdbuf", "-oL", client, endpoint, "--frames", "1000000",
                                  "--timeout", "120"], stdout=out, stderr=subprocess.STDOUT)
        clients.append((p, log))
    return clients


def stop_clients(clients):
    for p, _ in clients:
        if p.poll() is None:
            p.send_signal(signal.SIGCONT)  # a stopped process acts on SIGTERM only once resumed
            p.terminate()
    for p, _ in clients:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def run_once(build, variant, ranks, args, work):
    out = os.path.join(work, f"{variant}_np{ranks}")
    os.makedirs(out, exist_ok=True)
    for f in os.listdir(out):
        os.remove(os.path.join(out, f))
    threads = max(1, (os.cpu_count() or 1) // ranks)
    cmd = ["mpirun", "--oversubscribe", "--allow-run-as-root", "-np", str(ranks),
           os.path.join(build, "bin", "fluidray-mock-solver"),
           "--particles", str(args["particles"]), "--steps", str(args["steps"]),
           "--every", str(args["every"]), "--width", str(args["width"]),
           "--height", str(args["height"]), "--threads", str(threads), "--quiet", "--out", out]
    endpoint = f"tcp://127.0.0.1:{free_port()}"
    if variant.startswith("serve"):
        cmd += ["--serve", endpoint]
    if variant.endswith("async"):
        cmd.append("--async")
    n_clients = {"serve1": 1, "serve10": args["clients"]}.get(variant, 0)
    print(f"live: {variant}, {ranks} rank(s)", file=sys.stderr)
    # The clients start first and connect once the server binds: their start-up (a burst of
    # CPU on the shared cores) is not charged to the solver's steps; their steady state is.
    c0 = children_cpu_s()
    clients = start_clients(os.path.join(build, "bin", "fluidray-client"), endpoint, n_clients,
                            work)
    time.sleep(1.0 if n_clients else 0.0)
    c1, w0 = children_cpu_s(), time.monotonic()
    solver = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, stalled = [], None
    try:
        for line in solver.stdout:
            lines.append(line)
            if line.startswith("serving on") and n_clients > 1:
                p, log = clients[-1]
                for _ in range(300):  # its first frame, at most 30 s
                    if frames_seen(log) > 0:
                        break
                    time.sleep(0.1)
                p.send_signal(signal.SIGSTOP)
                stalled = frames_seen(log)
        solver.wait()
        wall = time.monotonic() - w0
        solver_cpu = children_cpu_s() - c1
    finally:
        if solver.poll() is None:
            solver.kill()
            solver.wait()
        stop_clients(clients)
    clients_cpu = children_cpu_s() - c0 - solver_cpu
    text = "".join(lines)
    if solver.returncode != 0:
        sys.stderr.write(text)
        sys.exit(f"live: {variant} on {ranks} rank(s) failed with exit code {solver.returncode}")
    done = DONE.search(text)
    if not done:
        sys.stderr.write(text)
        sys.exit("live: no done line from the mock solver")
    with open(os.path.join(out, "stats.jsonl")) as f:
        stats = [json.loads(l) for l in f if l.strip()]
    later = [s for s in stats if s["step"] > 0]  # step 0 has no solver step behind it
    steps = int(done.group(1))
    mean_step = float(done.group(2))
    blocked = [s["blocked_s"] for s in stats if s.get("blocked_s") is not None]
    frame = [s["preprocess_s"]["total"] + s["render_s"] for s in stats]
    watched = [frames_seen(log) for _, log in clients]
    return {
        "wall_s": wall, "cpu_s": solver_cpu, "clients_cpu_s": clients_cpu,
        "steps": steps, "frames": len(stats), "frames_skipped": int(done.group(4)),
        "solver_step_s_median": median([s["solver_step_s"] for s in later
                                        if s.get("solver_step_s") is not None]),
        "solver_step_s_mean": mean_step,
        # The solver thread's time per step, its waits inside fluidray_execute included.
        "step_with_waits_s": (steps * mean_step + sum(blocked)) / steps if steps else None,
        "blocked_s_median": median(blocked),
        "blocked_s_median_done_line": float(done.group(3)),
        "preprocess_plus_render_s_median": median(frame),
        "client_frames": watched,
        "stalled_client_frames_before_stop": stalled,
    }


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
    for name in ["fluidray-mock-solver", "fluidray-client"]:
        if not os.access(os.path.join(build, "bin", name), os.X_OK):
            sys.exit(f"live: {build}/bin/{name} not built")
    env = os.environ.get
    args = {"particles": int(env("PARTICLES", 20000)), "steps": int(env("STEPS", 45)),
            "every": int(env("EVERY", 15)), "width": int(env("WIDTH", 960)),
            "height": int(env("HEIGHT", 540)), "clients": int(env("CLIENTS", 10))}
    ranks = [int(x) for x in env("RANKS", "1 2").split()]
    repeat = max(1, int(env("REPEAT", 3)))
    dest = env("OUT", os.path.join(ROOT, "bench", "results", "live.json"))
    load_start, started = load_average(), time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    w0, c0 = time.monotonic(), children_cpu_s()
    runs = {(v, r): [] for r in ranks for v in VARIANTS}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(repeat):
            for r in ranks:
                for v in VARIANTS:
                    runs[(v, r)].append(run_once(build, v, r, args, work))

    def med(v, r, key):
        return median([x[key] for x in runs[(v, r)] if x[key] is not None])

    def ratio(a, b):
        return a / b if a is not None and b else None

    results = []
    for r in ranks:
        variants = {}
        for v in VARIANTS:
            variants[v] = {
                **{k: med(v, r, k) for k in ["solver_step_s_median", "solver_step_s_mean",
                                             "step_with_waits_s", "blocked_s_median",
                                             "preprocess_plus_render_s_median", "wall_s",
                                             "cpu_s", "clients_cpu_s", "frames",
                                             "frames_skipped"]},
                "repeats": runs[(v, r)]}
        base = variants["none"]
        against = {v: {k: ratio(variants[v][k], base[k])
                       for k in ["solver_step_s_median", "solver_step_s_mean",
                                 "step_with_waits_s", "wall_s"]}
                   for v in VARIANTS if v != "none"}
        # Ratios of medians over the repeats; each repeat's own ratio too, as the spread.
        per_repeat = {v: [ratio(a["solver_step_s_median"], b["solver_step_s_median"])
                          for a, b in zip(runs[(v, r)], runs[("none", r)])]
                      for v in VARIANTS if v != "none"}
        sync, asyn = variants["none"], variants["none_async"]
        results.append({
            "ranks": r, "threads_per_rank": max(1, (os.cpu_count() or 1) // r),
            "variants": variants, "ratios_against_no_server": against,
            "solver_step_ratio_per_repeat": per_repeat,
            "blocked": {
                "sync_blocked_s_median": sync["blocked_s_median"],
                "async_blocked_s_median": asyn["blocked_s_median"],
                "sync_preprocess_plus_render_s_median": sync["preprocess_plus_render_s_median"],
                "async_preprocess_plus_render_s_median": asyn["preprocess_plus_render_s_median"],
                "sync_over_frame": ratio(sync["blocked_s_median"],
                                         sync["preprocess_plus_render_s_median"]),
                "async_over_frame": ratio(asyn["blocked_s_median"],
                                          asyn["preprocess_plus_render_s_median"]),
                "async_over_sync": ratio(asyn["blocked_s_median"], sync["blocked_s_median"]),
                "target_async_over_frame": 0.2}})
    result = {
        "benchmark": "live", **args, "repeat": repeat, "variants": VARIANTS,
        "mode": "opaque, tank camera, frames and stats written (--out) in every variant",
        "client": "fluidray-client ENDPOINT --frames 1000000 --timeout 120 (JPEG q80)",
        "results": results,
        "machine": machine_facts(load_start, started, w0, c0)}
    write_result(result, dest)


if __name__ == "__main__":
    main()
