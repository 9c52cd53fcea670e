# python/examples/splishsplash_dambreak.py on a very small case: a real SPlisHSPlasH dam break
# (729 particles, 0.15 simulated seconds, 31 steps) rendered every 10 steps in-process.
import ctypes.util
import importlib.util
import json
import os
import subprocess
import sys

import pytest

EXAMPLE = os.path.join(os.path.dirname(__file__), "..", "..", "python", "examples",
                       "splishsplash_dambreak.py")


def test_dam_break_example_writes_frames_and_timing(tmp_path):
    # Not imported here: its import needs the example's libGLdispatch fix first.
    if importlib.util.find_spec("pysplishsplash") is None:
        pytest.skip("pysplishsplash is missing (scripts/setup installs 2.19.0)")
    if ctypes.util.find_library("GL") is None:
        pytest.skip("pysplishsplash's extension links the system's libGL.so.1 (Debian libgl1)")
    out = tmp_path / "frames"
    # A child process: SPlisHSPlasH keeps global state (the current simulation) per process.
    # Measured 1.9 s wall (load 3).
    run = subprocess.run([sys.executable, EXAMPLE, "--out", str(out), "--particle-radius", "0.05",
                          "--stop-at", "0.15", "--every", "10", "--width", "96", "--height", "54",
                          "--mode", "opaque"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert sorted(p.name for p in out.glob("frame_*.png")) == [
        "frame_000000.png", "frame_000010.png", "frame_000020.png", "frame_000030.png"]
    lines = [json.loads(l) for l in (out / "stats.jsonl").read_text().splitlines()]
    assert [l["step"] for l in lines] == [0, 10, 20, 30]
    assert all(l["particles"] == 729 and l["color_by"] == "velocity" for l in lines)
    assert all(l["solver_step_s"] is None or l["solver_step_s"] > 0 for l in lines)
    timing = json.loads((out / "timing.json").read_text())
    assert timing["frames"] == 4 and timing["particles"] == 729
    assert "solver step" in run.stdout and "fluidray frame" in run.stdout
