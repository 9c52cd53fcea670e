# Shared pieces of the Python binding's tests: a small seeded frame and the CLI it is compared to.
import os
import shutil

import numpy as np
import pytest


def make_frame(n_side=14, seed=3):
    """A seeded block of fluid on the paper's 0.4 h lattice, slightly jittered, with velocities
    and a scalar 'speed': about 1 900 particles, preprocessed in well under a second."""
    rng = np.random.default_rng(seed)
    h = 0.05
    g = np.arange(n_side) * 0.4 * h
    x, y, z = np.meshgrid(g, g[: n_side * 2 // 3], g, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    pos += rng.uniform(-0.02 * h, 0.02 * h, size=pos.shape)
    vel = rng.normal(0.0, 0.3, size=pos.shape)
    vel[:, 1] -= 2.0 * pos[:, 1]
    hs = np.full(len(pos), h) * rng.uniform(0.98, 1.02, size=len(pos))
    speed = np.linalg.norm(vel, axis=1)
    return pos, vel, hs, speed


@pytest.fixture(scope="session")
def frame():
    return make_frame()


@pytest.fixture(scope="session")
def cli():
    """build/bin/fluidray-render of the build that registered these tests (FLUIDRAY_RENDER)."""
    path = os.environ.get("FLUIDRAY_RENDER") or shutil.which("fluidray-render")
    if not path or not os.path.exists(path):
        pytest.skip("FLUIDRAY_RENDER is not set (run through ctest)")
    return path


def write_csv(path, pos, vel, hs, speed):
    """A CSV the CLI reads to the same doubles (repr round-trips exactly)."""
    with open(path, "w") as f:
        f.write("x,y,z,vx,vy,vz,h,speed\n")
        for p, v, h, s in zip(pos, vel, hs, speed):
            f.write(",".join(repr(float(c)) for c in (*p, *v, h, s)) + "\n")
