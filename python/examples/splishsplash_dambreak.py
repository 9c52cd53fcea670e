#!/usr/bin/env python3
"""A real SPlisHSPlasH dam break (pysplishsplash 2.19, DFSPH) rendered in-process by fluidray.

SPlisHSPlasH runs its own loop (SimulatorBase.run); after every time step it calls back here,
and every N steps the callback hands the solver's position and velocity buffers to a
fluidray.InSitu context without copying them (numpy views of SPlisHSPlasH's memory). fluidray
writes frame_%06d.png and one stats.jsonl line per drawn step into --out; the script prints the
solver's step time against fluidray's time and writes both into --out/timing.json.

    .venv/bin/python python/examples/splishsplash_dambreak.py --out frames --every 10
"""
import argparse
import ctypes
import json
import os
import sys
import time

# SPlisHSPlasH and fluidray each bring an OpenMP runtime (the wheel bundles its own libgomp).
# Threads that spin while waiting for work then take the cores from the other runtime's
# threads: measured with 729 particles, solver step 0.30 s and preprocessing 0.51 s spinning,
# 0.002 s and 0.014 s passive. Set before either runtime starts.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np

import fluidray


def import_pysplishsplash():
    # The wheel bundles its own libGLdispatch, which the system's libGLX (pulled in through
    # libGL) then calls into and crashes at import. Loading the system's copy first, globally,
    # makes both resolve to it (docs/PYTHON.md, "Examples").
    try:
        ctypes.CDLL("libGLdispatch.so.0", mode=ctypes.RTLD_GLOBAL)
    except OSError:
        pass  # no system libglvnd: the bundled copies are consistent on their own
    import pysplishsplash
    return pysplishsplash


def dam_break_scene(path, particle_radius):
    """SPlisHSPlasH's own DamBreakModel scene with another particle radius and particle-sampled
    walls (Akinci 2012: no volume map to build first)."""
    data = os.path.join(os.path.dirname(sys.executable), "data")  # where the wheel puts it
    with open(os.path.join(data, "Scenes", "DamBreakModel.json")) as f:
        scene = json.load(f)
    scene["Configuration"]["particleRadius"] = particle_radius
    scene["Configuration"]["boundaryHandlingMethod"] = 0
    scene["RigidBodies"][0]["geometryFile"] = os.path.join(data, "models", "UnitBox.obj")
    with open(path, "w") as f:
        json.dump(scene, f, indent=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="dambreak_frames", help="folder for PNGs and stats")
    ap.add_argument("--particle-radius", type=float, default=0.025,
                    help="SPH particle radius r (h = 5 r); 0.025 gives 8 000 particles")
    ap.add_argument("--stop-at", type=float, default=1.0, help="simulated seconds")
    ap.add_argument("--every", type=int, default=10, help="render every N solver steps")
    ap.add_argument("--width", type=int, default=960)
    ap.add_argument("--height", type=int, default=540)
    ap.add_argument("--mode", default="shadows", help="opaque, shadows, ao or transparent")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    sph = import_pysplishsplash()
    scene = os.path.abspath(os.path.join(args.out, "scene.json"))
    dam_break_scene(scene, args.particle_radius)

    base = sph.Exec.SimulatorBase()
    base.init(sceneFile=scene, useCache=False, outputDir=os.path.abspath(args.out),
              initialPause=False, useGui=False, stopAt=args.stop_at)
    # The tank is 4 x 3 x 1.5 around (0, 1.5, 0): a fixed view of it from the front, above.
    camera = fluidray.Camera(eye=(0.0, 2.6, 5.2), target=(0.0, 0.6, 0.0), up=(0, 1, 0), fov=45)
    viz = fluidray.InSitu(out_dir=args.out, every=args.every, width=args.width,
                          height=args.height, mode=args.mode, color_by="velocity",
                          colormap="viridis", range=(0.0, 4.0), camera=camera)
    h = 5.0 * args.particle_radius
    state = dict(step=0, solver_s=[], fluidray_s=[], last=None, particles=0)

    def after_step():
        now = time.perf_counter()
        # The solver's time for this step: since the previous callback returned.
        step_s = now - state["last"] if state["last"] is not None else -1.0
        if step_s >= 0:
            state["solver_s"].append(step_s)
        step = state["step"]
        if step % args.every == 0:
            fluid = sph.Simulation.getCurrent().getFluidModel(0)
            n = fluid.numActiveParticles()
            # Views of SPlisHSPlasH's float32 buffers (no copy); the buffers are longer than the
            # active particles (room for emitters), so the first n rows.
            positions = np.asarray(fluid.getFieldBuffer("position"))[:n]
            velocities = np.asarray(fluid.getFieldBuffer("velocity"))[:n]
            t0 = time.perf_counter()
            viz.execute(step, positions, h=h, velocities=velocities,
                        attributes={"velocity": velocities},
                        time=sph.TimeManager.getCurrent().getTime(), solver_step_s=step_s)
            state["fluidray_s"].append(time.perf_counter() - t0)
            state["particles"] = n
        state["step"] += 1
        state["last"] = time.perf_counter()

    base.setTimeStepCB(after_step)
    t_run = time.perf_counter()
    base.run()
    run_s = time.perf_counter() - t_run
    viz.close()

    solver = np.array(state["solver_s"])
    render = np.array(state["fluidray_s"])
    lines = [json.loads(l) for l in open(os.path.join(args.out, "stats.jsonl"))]
    timing = {
        "particles": state["particles"], "steps": state["step"], "frames": len(render),
        "solver_step_s_mean": float(solver.mean()) if len(solver) else None,
        "solver_step_s_median": float(np.median(solver)) if len(solver) else None,
        "fluidray_frame_s_mean": float(render.mean()) if len(render) else None,
        "preprocess_s_mean": float(np.mean([l["preprocess_s"]["total"] for l in lines])),
        "render_s_mean": float(np.mean([l["render_s"] for l in lines])),
        "run_s": run_s, "every": args.every, "width": args.width, "height": args.height,
        "mode": args.mode,
    }
    with open(os.path.join(args.out, "timing.json"), "w") as f:
        json.dump(timing, f, indent=1)
    print(f"{timing['particles']} particles, {timing['steps']} solver steps, "
          f"{timing['frames']} frames: solver step {timing['solver_step_s_mean']:.4f} s, "
          f"fluidray frame {timing['fluidray_frame_s_mean']:.4f} s (preprocess "
          f"{timing['preprocess_s_mean']:.4f} s + render {timing['render_s_mean']:.4f} s)")
    return timing


if __name__ == "__main__":
    main()
