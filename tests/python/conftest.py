# Shared pieces of the Python binding's tests: a small seeded frame, the CLI it is compared to
# and a PNG reader (numpy and the standard library only: the numpy 2 environment has no more).
import os
import shutil
import struct
import zlib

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


def read_png(path):
    """An 8-bit, non-interlaced greyscale/RGB/RGBA PNG (what the CLI writes) as (H, W, C) uint8."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    width, height, depth, colour, _, _, interlace = header
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour]
    assert depth == 8 and interlace == 0, f"{path}: bit depth {depth}, interlace {interlace}"
    raw = zlib.decompress(idat)
    row_bytes, c = width * channels, channels
    out = np.zeros((height, row_bytes), np.uint8)
    prev = np.zeros(row_bytes, np.int32)
    for y in range(height):
        start = y * (row_bytes + 1)
        filt = raw[start]
        line = np.frombuffer(raw, np.uint8, row_bytes, start + 1).astype(np.int32)
        if filt == 2:
            line = (line + prev) & 255
        elif filt in (1, 3, 4):  # sequential along the row: each byte needs the one c before
            line = line.tolist()
            up = prev.tolist()
            for i in range(row_bytes):
                a = line[i - c] if i >= c else 0
                b, d = up[i], (up[i - c] if i >= c else 0)
                if filt == 1:
                    pred = a
                elif filt == 3:
                    pred = (a + b) >> 1
                else:
                    pa, pb, pc = abs(b - d), abs(a - d), abs(a + b - 2 * d)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else d)
                line[i] = (line[i] + pred) & 255
            line = np.array(line, np.int32)
        else:
            assert filt == 0, f"{path}: filter type {filt}"
        out[y] = line
        prev = line
    return out.reshape(height, width, channels)
