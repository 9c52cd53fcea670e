"""Facts about this machine for the benchmark scripts' JSON (the C++ benchmarks have theirs in
bench_common.hpp): load average, CPU model, CPU time of finished child processes."""
import json
import os
import resource
import time


def load_average():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


def cpu_model():
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return "unknown"


def children_cpu_s():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def machine_facts(load_start, started_utc, wall_start, cpu_start, nproc=None):
    """The "machine" object of a result: load at start and end, wall and CPU seconds since
    wall_start (time.monotonic()) and cpu_start (children_cpu_s())."""
    return {"nproc": nproc or os.cpu_count(), "cpu_model": cpu_model(),
            "load_average_start": load_start, "load_average_end": load_average(),
            "started_utc": started_utc, "benchmark_wall_s": time.monotonic() - wall_start,
            "benchmark_cpu_s": children_cpu_s() - cpu_start}


def write_result(result, dest):
    """Prints the result as JSON and writes it to dest (its folder created)."""
    text = json.dumps(result, indent=2)
    print(text)
    os.makedirs(os.path.dirname(dest), exist_ok=True)
    with open(dest, "w") as f:
        f.write(text + "\n")
