#!/usr/bin/env bash
# In-situ benchmark: the mock SPH solver rendering itself through the C ABI at several particle
# counts and rank counts; prints JSON (solver step, preprocess, render, gather seconds per
# visualised frame, and the in-situ overhead ratio) and writes bench/results/insitu.json.
# Usage: bench/insitu/run.sh [BUILD_DIR]   env: SIZES="20000 500000" RANKS="1 2" STEPS=20 EVERY=10
#        WIDTH=960 HEIGHT=540 MODE=opaque THREADS (per rank; default cores / ranks)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
bin=$build/bin/fluidray-mock-solver
[ -x "$bin" ] || { echo "insitu: $bin not built" >&2; exit 1; }
sizes=${SIZES:-"20000 500000"}
ranks=${RANKS:-"1 2"}
steps=${STEPS:-20}
every=${EVERY:-10}
width=${WIDTH:-960}
height=${HEIGHT:-540}
mode=${MODE:-opaque}
cores=$(nproc)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

runs=()
for n in $sizes; do
  for np in $ranks; do
    threads=${THREADS:-$(( cores / np > 0 ? cores / np : 1 ))}
    out=$work/n${n}_np${np}
    echo "insitu: $n particles, $np rank(s) x $threads thread(s)" >&2
    mpirun --oversubscribe --allow-run-as-root -np "$np" "$bin" --particles "$n" --steps "$steps" \
        --every "$every" --width "$width" --height "$height" --mode "$mode" --threads "$threads" \
        --quiet --out "$out" > "$out.log" 2>&1 || { cat "$out.log" >&2; exit 1; }
    runs+=("$n:$np:$threads:$out")
  done
done

mkdir -p "$root/bench/results"
python3 - "$root/bench/results/insitu.json" "$steps" "$every" "$width" "$height" "$mode" "${runs[@]}" <<'PY'
import json, sys, statistics, platform
dest, steps, every, width, height, mode = sys.argv[1:7]
results = []
for spec in sys.argv[7:]:
    n, np_, threads, out = spec.split(":", 3)
    lines = [json.loads(l) for l in open(out + "/stats.jsonl") if l.strip()]
    later = [l for l in lines if l["step"] > 0] or lines  # step 0 has no solver steps behind it
    def mean(f):
        return statistics.mean(f(l) for l in later)
    solver = mean(lambda l: l["solver_step_s"])
    pre = mean(lambda l: l["preprocess_s"]["total"])
    render = mean(lambda l: l["render_s"])
    gather = mean(lambda l: l.get("gather_s", 0.0))
    results.append({
        "requested_particles": int(n), "particles": lines[0]["particles"], "ranks": int(np_),
        "threads_per_rank": int(threads), "frames": len(lines),
        "thick_particles": lines[-1].get("thick_particles"),
        "solver_step_s": solver, "preprocess_s": pre, "render_s": render, "gather_s": gather,
        # Cost of one visualised frame in solver steps, and the overhead at this --every.
        "frame_over_step": (pre + render) / solver if solver > 0 else None,
        "overhead_at_every": (pre + render) / (solver * int(every)) if solver > 0 else None,
    })
doc = {"benchmark": "insitu", "host": platform.node(), "steps": int(steps), "every": int(every),
       "width": int(width), "height": int(height), "mode": mode, "runs": results}
text = json.dumps(doc, indent=2)
print(text)
open(dest, "w").write(text + "\n")
PY
