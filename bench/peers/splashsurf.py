"""splashsurf (pysplashsurf 0.14.1) as a mesh producer for bench_peers: reads a legacy VTK
particle frame, reconstructs its surface once and writes <frame>__<pipeline>__s<spacing>.mesh.bin
and .json in the contract of bench/peers/make_meshes.py (which runs the sweep, one process per
run). Run with /work/main/.venv/bin/python, RAYON_NUM_THREADS=2 for splashsurf's thread pool:

  splashsurf.py --frame NAME --vtk FILE --pipeline P --spacing-rel S [--radius R] [--out DIR]

Pipelines, with the settings splashsurf's README gives (smoothing length 2.0 and the cube size in
particle radii, iso 0.6 of the colour field, rest density 1000: it cancels in m/rho):
  splashsurf           marching cubes of the isotropic SPH colour field, no post-processing;
  splashsurf_smoothed  the README's recommended pipeline on top: MC cleanup, weighted Laplacian
                       smoothing (25 iterations, feature weights; Loeschner et al. 2023), i.e.
                       splashsurf's answer to the bumpy isotropic surface. splashsurf 0.14.1 has
                       no anisotropic-kernel option (its CLI and Python API list none).
--spacing-rel is the cube size over the particle spacing (2 radii): the README's 0.5 radii is 1/4.
The Python API does not expose the CLI's profiler, so the stages are timed here.
"""
import argparse
import json
import os
import resource
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import machine  # noqa: E402  (bench/machine.py)

PIPELINES = ("splashsurf", "splashsurf_smoothed")
DEFAULT_OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build-peers",
                           "peers_meshes")

VTK_TYPES = {"float": ">f4", "double": ">f8", "int": ">i4", "unsigned_int": ">u4",
             "long": ">i8", "unsigned_long": ">u8", "short": ">i2", "unsigned_short": ">u2",
             "char": "i1", "unsigned_char": "u1", "vtktypeint64": ">i8", "vtkidtype": ">i8"}


def _tokens(buf, pos):
    """The next header line's words and the offset after it."""
    end = buf.index(b"\n", pos)
    return buf[pos:end].decode("ascii", "replace").split(), end + 1


def read_vtk(path):
    """Positions (n x 3 float64) and the scalar point arrays (name -> 1-d array) of a legacy VTK
    file, ASCII or binary (big-endian), POINT_DATA as SCALARS/VECTORS or a FIELD block. Only what
    the peers need; fluidray's own reader (lib/io/vtk.cpp) is the full one."""
    with open(path, "rb") as f:
        buf = f.read()
    pos = buf.index(b"\n") + 1
    _, pos = _tokens(buf, pos)  # title
    words, pos = _tokens(buf, pos)
    binary = words[0].upper() == "BINARY"
    arrays, points, n = {}, None, 0

    def block(count, vtype, pos):
        if binary:
            dt = np.dtype(VTK_TYPES[vtype.lower()])
            a = np.frombuffer(buf, dt, count, pos)
            return a.astype(np.float64), pos + count * dt.itemsize
        values, have = [], 0
        while have < count:
            line, pos = _tokens(buf, pos)
            values += line
            have = len(values)
        return np.array(values[:count], np.float64), pos

    while pos < len(buf):
        if buf.find(b"\n", pos) < 0:
            break
        words, pos = _tokens(buf, pos)
        if not words:
            continue
        key = words[0].upper()
        if key == "POINTS":
            n = int(words[1])
            p, pos = block(3 * n, words[2], pos)
            points = p.reshape(n, 3)
        elif key in ("SCALARS", "VECTORS"):
            comps = 3 if key == "VECTORS" else (int(words[3]) if len(words) > 3 else 1)
            if key == "SCALARS":
                _, pos = _tokens(buf, pos)  # LOOKUP_TABLE
            a, pos = block(comps * n, words[2], pos)
            if comps == 1:
                arrays[words[1]] = a
        elif key == "FIELD":
            for _ in range(int(words[2])):
                w, pos = _tokens(buf, pos)
                while not w:
                    w, pos = _tokens(buf, pos)
                comps, tuples = int(w[1]), int(w[2])
                a, pos = block(comps * tuples, w[3], pos)
                if comps == 1:
                    arrays[w[0]] = a
        elif key in ("CELLS", "CELL_TYPES"):
            count = int(words[2]) if key == "CELLS" else int(words[1])
            _, pos = block(count, "int", pos)
        elif key == "METADATA":  # skipped up to its blank line
            pos = buf.index(b"\n\n", pos) + 2
    if points is None:
        raise ValueError(f"{path}: no POINTS")
    return points, arrays


def write_mesh(stem, vertices, triangles):
    """stem.mesh.bin: "FRMESH1\\n", uint64 vertex and triangle counts, float32 xyz, uint32 ids."""
    v = np.ascontiguousarray(vertices, dtype="<f4")
    t = np.ascontiguousarray(triangles, dtype="<u4")
    with open(stem + ".mesh.bin", "wb") as f:
        f.write(b"FRMESH1\n")
        f.write(np.array([len(v), len(t)], "<u8").tobytes())
        f.write(v.tobytes())
        f.write(t.tobytes())


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def particle_radius(arrays, given):
    """The given radius, else 0.2 x the mean h (fluidray-generate's lattice is 0.4 h)."""
    if given:
        return given
    for name in ("h", "smoothing_length", "hsml"):
        if name in arrays:
            return 0.2 * float(arrays[name].mean())
    raise ValueError("no --radius and no h array in the file")


def setting_name(spacing_rel):
    return f"s{spacing_rel:g}"


def run_one(a):
    """One reconstruction in this process; writes the mesh and its json."""
    import pysplashsurf

    rss0, wall0, cpu0 = rss_bytes(), time.monotonic(), time.process_time()
    load = machine.load_average()
    points, arrays = read_vtk(a.vtk)
    r = particle_radius(arrays, a.radius)
    t_read = time.monotonic()
    # smoothing_length and cube_size in particle radii, as the CLI takes them.
    params = dict(particle_radius=r, rest_density=1000.0, smoothing_length=2.0,
                  cube_size=2.0 * a.spacing_rel, iso_surface_threshold=0.6)
    smoothing = dict(mesh_cleanup=True, mesh_smoothing_weights=True, mesh_smoothing_iters=25) \
        if a.pipeline == "splashsurf_smoothed" else {}
    mesh_data, _ = pysplashsurf.reconstruction_pipeline(
        np.ascontiguousarray(points, np.float32), **params, **smoothing, multi_threading=True,
        subdomain_grid=True)
    setting = {**params, **smoothing,
               "threads": int(os.environ.get("RAYON_NUM_THREADS", "0")) or os.cpu_count()}
    mesh = mesh_data.mesh
    vertices, triangles = np.asarray(mesh.vertices), np.asarray(mesh.triangles)
    t_rec = time.monotonic()
    cpu = time.process_time() - cpu0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    stem = os.path.join(a.out, f"{a.frame}__{a.pipeline}__{setting_name(a.spacing_rel)}")
    write_mesh(stem, vertices, triangles)
    result = {"frame": a.frame, "pipeline": a.pipeline, "setting": setting,
              "spacing_rel": a.spacing_rel, "particles": len(points),
              "time_s": t_rec - wall0, "cpu_s": cpu, "peak_rss_bytes": peak - rss0,
              "stages": {"read_s": t_read - wall0, "reconstruct_s": t_rec - t_read,
                         "write_s": time.monotonic() - t_rec},
              "triangles": len(triangles), "vertices": len(vertices),
              "machine": {"nproc": os.cpu_count(), "load": load,
                          "load_end": machine.load_average()}}
    with open(stem + ".json", "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps({k: result[k] for k in ("frame", "pipeline", "spacing_rel", "time_s",
                                             "cpu_s", "peak_rss_bytes", "triangles")}))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frame", required=True, choices=("splishsplash", "dam_break"))
    p.add_argument("--vtk", required=True)
    p.add_argument("--radius", type=float, default=0.0,
                   help="particle radius (default: 0.2 x the mean h of the file)")
    p.add_argument("--pipeline", choices=PIPELINES, default="splashsurf")
    p.add_argument("--spacing-rel", type=float, default=0.25)
    p.add_argument("--out", default=DEFAULT_OUT)
    a = p.parse_args()
    a.out = os.path.abspath(a.out)
    os.makedirs(a.out, exist_ok=True)
    run_one(a)


if __name__ == "__main__":
    main()
