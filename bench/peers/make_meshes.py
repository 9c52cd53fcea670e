"""Makes the isotropic peers' meshes that bench_peers renders and compares (issue 11): writes the
two frames' particle files, runs every producer at every grid spacing, one process per run, and
prints a table of what it made.

  /usr/bin/python3 bench/peers/make_meshes.py [--build build-meshpeers] [--out DIR] [--only vdb]

Frames: splishsplash = /work/shared/data/dambreak_splishsplash_t2.00.vtk (particle radius 0.008;
fluidray renders it at h = 5 x 0.008); dam_break = fluidray-generate --scene dambreak --particles
586000 --seed 1 (lattice 0.4 h, so the radius is 0.2 h), written to <out>/dam_break.vtk.
Producers (their settings are in their header comments):
  splashsurf, splashsurf_smoothed   bench/peers/splashsurf.py under scripts/setup's .venv,
                                    RAYON_NUM_THREADS=2;
  p2ls, p2ls_dse                    bench_peers_vdb (bench/peers_vdb.cpp, OpenVDB, 2 TBB threads).
Grid spacing (MC cube or voxel) = 1, 1/2, 1/4, 1/8 x the particle spacing (2 radii). A run whose
cost, predicted from the pipeline's previous spacing (cpu_s / 2 threads: the wall time on idle
cores) is past 60 s or 8 GiB is skipped; its .json then holds "skipped" and why. The prediction
grows x4 per halving for splashsurf (its grid is the band around the surface) and x8 for OpenVDB
(ParticlesToLevelSet leaves the fluid's interior active: the cost is the volume's).

File contract (bench_peers reads it), per run in <out> (default build-peers/peers_meshes):
  <frame>__<pipeline>__s<spacing_rel>.mesh.bin  little endian: 8 bytes "FRMESH1\\n", uint64
      vertex count, uint64 triangle count, float32 x,y,z per vertex (world units, the particle
      file's coordinates), uint32 three vertex indices per triangle;
  <same>.json  {"frame", "pipeline", "setting": {...}, "spacing_rel": grid / particle spacing,
      "time_s": read + reconstruct wall s, "cpu_s": the same in CPU s, "peak_rss_bytes": peak
      RSS of the run's process minus its RSS before reading, "stages": {"read_s", ...},
      "triangles", "machine": {"nproc", "load": 1/5/15-min load average at the start}}.
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SPACINGS = (1.0, 0.5, 0.25, 0.125)
THREADS = 2
TIME_BUDGET_S, RSS_BUDGET = 60.0, 8 << 30
RUN_TIMEOUT_S = 900  # a run that the prediction let through but that hangs
SPLISHSPLASH = "/work/shared/data/dambreak_splishsplash_t2.00.vtk"


def producers(build, venv_python):
    """pipeline -> the command line of one run, given frame, vtk, radius, spacing, out."""
    def splashsurf(pipeline):
        return lambda f, vtk, r, s, out: [
            venv_python, os.path.join(HERE, "splashsurf.py"), "--frame", f, "--vtk", vtk,
            "--pipeline", pipeline, "--spacing-rel", str(s), "--out", out] + (
            ["--radius", str(r)] if r else [])

    def vdb(pipeline):
        return lambda f, vtk, r, s, out: [
            os.path.join(build, "bin", "bench_peers_vdb"), "--in", vtk, "--frame", f,
            "--pipeline", pipeline, "--spacing-rel", str(s), "--threads", str(THREADS),
            "--out", out] + (["--radius", str(r)] if r else [])

    return {"splashsurf": splashsurf("splashsurf"),
            "splashsurf_smoothed": splashsurf("splashsurf_smoothed"),
            "p2ls": vdb("p2ls"), "p2ls_dse": vdb("p2ls_dse")}


def frames(build, out):
    """frame -> (particle file, particle radius or 0 for 0.2 x the file's mean h)."""
    dam = os.path.join(out, "dam_break.vtk")
    if not os.path.exists(dam):
        subprocess.run([os.path.join(build, "bin", "fluidray-generate"), "--scene", "dambreak",
                        "--particles", "586000", "--seed", "1", "--out", dam], check=True)
    return {"splishsplash": (SPLISHSPLASH, 0.008), "dam_break": (dam, 0.0)}


GROWTH = {"splashsurf": 4, "splashsurf_smoothed": 4, "p2ls": 8, "p2ls_dse": 8}


def skip_reason(last, growth):
    """Why the next (half) spacing is not run, or None."""
    if last is None:
        return None
    if "skipped" in last:
        return f"spacing {last['spacing_rel']:g} was skipped"
    t, m = growth * last["cpu_s"] / THREADS, growth * last["peak_rss_bytes"]
    if t <= TIME_BUDGET_S and m <= RSS_BUDGET:
        return None
    return (f"predicted {t:.0f} s on {THREADS} idle cores and {m / 2**30:.1f} GiB from spacing "
            f"{last['spacing_rel']:g} (budget {TIME_BUDGET_S:.0f} s, {RSS_BUDGET >> 30} GiB)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", default=os.path.join(ROOT, "build-meshpeers"),
                   help="build folder with bin/bench_peers_vdb and bin/fluidray-generate")
    p.add_argument("--out", default=os.path.join(ROOT, "build-peers", "peers_meshes"))
    p.add_argument("--venv-python", default=os.path.join(ROOT, ".venv", "bin", "python"))
    p.add_argument("--only", nargs="*", help="pipelines to run (default: all)")
    p.add_argument("--frames", nargs="*", default=["splishsplash", "dam_break"])
    a = p.parse_args()
    os.makedirs(a.out, exist_ok=True)
    cmds = producers(os.path.abspath(a.build), a.venv_python)
    env = dict(os.environ, RAYON_NUM_THREADS=str(THREADS))
    rows = []
    for frame, (vtk, radius) in frames(a.build, a.out).items():
        if frame not in a.frames:
            continue
        for pipeline, cmd in cmds.items():
            if a.only and pipeline not in a.only:
                continue
            last = None
            for s in SPACINGS:
                stem = os.path.join(a.out, f"{frame}__{pipeline}__s{s:g}")
                reason = skip_reason(last, GROWTH[pipeline])
                if reason is None:
                    try:
                        subprocess.run(cmd(frame, vtk, radius, s, a.out), env=env, check=True,
                                       timeout=RUN_TIMEOUT_S, stdout=subprocess.DEVNULL)
                    except subprocess.TimeoutExpired:
                        reason = f"killed after {RUN_TIMEOUT_S} s"
                if reason is not None:
                    with open(stem + ".json", "w") as f:
                        json.dump({"frame": frame, "pipeline": pipeline, "spacing_rel": s,
                                   "skipped": reason}, f, indent=2)
                    rows.append((frame, pipeline, s, reason))
                    last = {"skipped": reason, "spacing_rel": s}
                    continue
                with open(stem + ".json") as f:
                    last = json.load(f)
                rows.append((frame, pipeline, s, last))
                print(f"{frame} {pipeline} {s:g}: {last['time_s']:.2f} s, "
                      f"{last['cpu_s']:.2f} CPU s, {last['peak_rss_bytes'] / 2**20:.0f} MiB, "
                      f"{last['triangles']} triangles, load {last['machine']['load'][0]}",
                      flush=True)
    print("\nframe         pipeline             spacing    wall s   CPU s    MiB   triangles")
    for frame, pipeline, s, r in rows:
        if isinstance(r, str):
            print(f"{frame:13} {pipeline:20} {s:7g}   skipped: {r}")
        else:
            print(f"{frame:13} {pipeline:20} {s:7g} {r['time_s']:9.2f} {r['cpu_s']:7.2f} "
                  f"{r['peak_rss_bytes'] / 2**20:6.0f} {r['triangles']:11d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
