#!/usr/bin/env python3
# Writes the CLI's "inputs nobody has tried" into the folder given (at test time, so the
# repository keeps no copies): Inf positions, NaN/Inf colour attributes (and the same block
# without them), all particles at one point, a block 1e7 from the origin with h = 1e-3 and the same block at the origin, an empty PLY.
import math
import os
import sys

out = sys.argv[1]
os.makedirs(out, exist_ok=True)


def block(offset, dx, h, n=8):
    """n^3 particles on a lattice of spacing dx (0.4 h: the paper's ideal spacing) from offset."""
    return [(offset + dx * a, offset + dx * b, offset + dx * c, h, 20.0 + (a + b + c) % 7)
            for a in range(n) for b in range(n) for c in range(n)]


def write_csv(name, rows):
    with open(os.path.join(out, name), "w") as f:
        f.write("x,y,z,h,temperature\n")
        for r in rows:
            f.write(",".join(repr(float(v)) for v in r) + "\n")


base = block(0.0, 0.02, 0.05)
write_csv("clean.csv", base)
rows = list(base)
rows[3] = (math.inf,) + rows[3][1:]
write_csv("inf_position.csv", rows)
for name, value in (("nan_colour.csv", math.nan), ("inf_colour.csv", math.inf)):
    rows = list(base)
    rows[5] = rows[5][:4] + (value,)
    write_csv(name, rows)
write_csv("one_point.csv", [(0.5, 0.5, 0.5, 0.05, 3.0)] * 50)
write_csv("near.csv", block(0.0, 4e-4, 1e-3))
write_csv("far.csv", block(1e7, 4e-4, 1e-3))
with open(os.path.join(out, "empty.ply"), "w") as f:
    f.write("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
            "property float z\nend_header\n")
