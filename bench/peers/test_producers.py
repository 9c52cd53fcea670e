"""ctest bench.peers_vdb / bench.peers_splashsurf: the mesh producers of make_meshes.py on tiny
frames write a mesh.bin that is closed (every edge in exactly two triangles) at the expected
radius and extent, and a json that follows the contract.

  test_producers.py vdb --exe build/bin/bench_peers_vdb
  test_producers.py splashsurf --python .venv/bin/python   (exit 77, skipped, without pysplashsurf)
"""
import argparse
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
from collections import Counter

HERE = os.path.dirname(os.path.abspath(__file__))
R = 0.01  # particle radius of the tiny frames
CENTRE = (0.1, 0.2, 0.3)
CONTRACT = ("frame", "pipeline", "setting", "spacing_rel", "time_s", "cpu_s", "peak_rss_bytes",
            "stages", "triangles", "machine")


def read_mesh(path):
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"FRMESH1\n", data[:8]
    nv, nt = struct.unpack_from("<QQ", data, 8)
    assert len(data) == 24 + 12 * nv + 12 * nt, (len(data), nv, nt)
    v = struct.unpack_from(f"<{3 * nv}f", data, 24)
    t = struct.unpack_from(f"<{3 * nt}I", data, 24 + 12 * nv)
    return [v[3 * i:3 * i + 3] for i in range(nv)], [t[3 * i:3 * i + 3] for i in range(nt)]


def check_closed(tris, nv, what):
    edges = Counter()
    for a, b, c in tris:
        assert max(a, b, c) < nv and len({a, b, c}) == 3, (what, a, b, c)
        for e in ((a, b), (b, c), (c, a)):
            edges[tuple(sorted(e))] += 1
    bad = [e for e, n in edges.items() if n != 2]
    assert not bad, f"{what}: {len(bad)} edges not in exactly two triangles, e.g. {bad[:3]}"


def lattice(n):
    """n^3 points on a lattice of spacing 2R, its lower corner at CENTRE."""
    return [tuple(CENTRE[d] + 2 * R * (i, j, k)[d] for d in range(3))
            for i in range(n) for j in range(n) for k in range(n)]


def check_json(stem, frame, pipeline, spacing, triangles):
    with open(stem + ".json") as f:
        j = json.load(f)
    missing = [k for k in CONTRACT if k not in j]
    assert not missing, f"{stem}.json lacks {missing}"
    assert (j["frame"], j["pipeline"], j["spacing_rel"], j["triangles"]) == \
        (frame, pipeline, spacing, triangles), j
    assert j["time_s"] > 0 and j["cpu_s"] > 0 and j["peak_rss_bytes"] >= 0, j
    assert "read_s" in j["stages"] and j["machine"]["nproc"] >= 1, j


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, f"{cmd}\n{r.stdout}\n{r.stderr}"


def test_vdb(exe, out):
    # One particle: a sphere of radius 2R (radius_scale 2) whose MC vertices lie on the sphere
    # within the voxel's interpolation error (measured: 0 to -0.043 R at voxel R/2).
    one = os.path.join(out, "one.csv")
    with open(one, "w") as f:
        f.write("x,y,z,h\n%g,%g,%g,%g\n" % (CENTRE + (5 * R,)))  # h = 5R: radius 0.2 h = R
    run([exe, "--in", one, "--frame", "dam_break", "--spacing-rel", "0.25", "--out", out])
    stem = os.path.join(out, "dam_break__p2ls__s0.25")
    v, t = read_mesh(stem + ".mesh.bin")
    check_closed(t, len(v), "one sphere")
    d = [math.dist(p, CENTRE) for p in v]
    assert -0.06 * R < min(d) - 2 * R and max(d) - 2 * R < 0.01 * R, (min(d), max(d))
    check_json(stem, "dam_break", "p2ls", 0.25, len(t))

    # A 4^3 lattice block, both pipelines: closed, and its box is the lattice's grown by the
    # sphere radius (2R; the filtered one erodes what it dilated), less the MC's rounding of
    # the sphere's pole at voxel R (measured: 0.30 R inside, 0.32 R filtered).
    block = os.path.join(out, "block.csv")
    with open(block, "w") as f:
        f.write("x,y,z\n" + "".join("%g,%g,%g\n" % p for p in lattice(4)))
    for pipeline in ("p2ls", "p2ls_dse"):
        run([exe, "--in", block, "--frame", "splishsplash", "--radius", str(R), "--pipeline",
             pipeline, "--spacing-rel", "0.5", "--out", out])
        stem = os.path.join(out, f"splishsplash__{pipeline}__s0.5")
        v, t = read_mesh(stem + ".mesh.bin")
        check_closed(t, len(v), pipeline)
        for d in range(3):
            lo, hi = min(p[d] for p in v), max(p[d] for p in v)
            assert abs(lo - (CENTRE[d] - 2 * R)) < 0.5 * R, (pipeline, d, lo)
            assert abs(hi - (CENTRE[d] + 8 * R)) < 0.5 * R, (pipeline, d, hi)
        check_json(stem, "splishsplash", pipeline, 0.5, len(t))


def test_splashsurf(python, out):
    # A 6^3 block in ASCII legacy VTK (the shared frames are binary; both parse by hand): the
    # colour-field surface is closed and lies outside the outer particle centres by about a
    # radius (measured: 1.15 R plain, 1.01 R smoothed).
    vtk = os.path.join(out, "block.vtk")
    pts = lattice(6)
    with open(vtk, "w") as f:
        f.write("# vtk DataFile Version 3.0\nblock\nASCII\nDATASET POLYDATA\n")
        f.write(f"POINTS {len(pts)} float\n" + "".join("%g %g %g\n" % p for p in pts))
    env = dict(os.environ, RAYON_NUM_THREADS="2")
    for pipeline in ("splashsurf", "splashsurf_smoothed"):
        cmd = [python, os.path.join(HERE, "splashsurf.py"), "--frame", "dam_break", "--vtk", vtk,
               "--radius", str(R), "--pipeline", pipeline, "--spacing-rel", "0.25", "--out", out]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env)
        assert r.returncode == 0, f"{cmd}\n{r.stdout}\n{r.stderr}"
        stem = os.path.join(out, f"dam_break__{pipeline}__s0.25")
        v, t = read_mesh(stem + ".mesh.bin")
        check_closed(t, len(v), pipeline)
        for d in range(3):
            lo, hi = min(p[d] for p in v), max(p[d] for p in v)
            assert 0.75 * R < CENTRE[d] - lo < 1.5 * R, (pipeline, d, lo)
            assert 0.75 * R < hi - (CENTRE[d] + 10 * R) < 1.5 * R, (pipeline, d, hi)
        check_json(stem, "dam_break", pipeline, 0.25, len(t))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("which", choices=("vdb", "splashsurf"))
    p.add_argument("--exe")
    p.add_argument("--python")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as out:
        if a.which == "vdb":
            test_vdb(a.exe, out)
        else:
            probe = subprocess.run([a.python, "-c", "import pysplashsurf, numpy"],
                                   capture_output=True) if os.path.exists(a.python) else None
            if probe is None or probe.returncode != 0:
                print(f"skipped: {a.python} cannot import pysplashsurf (scripts/setup makes it)")
                return 77
            test_splashsurf(a.python, out)
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
