#!/usr/bin/env python3
"""Writes the seed inputs of fuzz_frame (corpus/frame/): byte streams that frame.cpp decodes
into valid frames (a 2x2x2 block, with h, velocity, kind, an attribute, neighbour lists,
ghosts). Run it after changing the decoding in frame.cpp."""
import os

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "frame")


def val(x):  # a float value byte: (b - 100) / 64
    return int(round(x * 64)) + 100


def block():  # 8 positions, spacing 5/64 (h = 0.1)
    return [val(c * 5 / 64) for i in range(8) for c in ((i & 1), (i >> 1) & 1, (i >> 2) & 1)]


def array(flags, values):  # flags, the strides byte, then one byte per value
    return [flags, 0] + values


ABSENT = [0]


def frame(owned=8, ghosts=0, h=ABSENT, vel=ABSENT, kind=ABSENT, offsets=ABSENT, indices=ABSENT,
          attributes=(), colour=0, mode=0, positions=None):
    b = [8, 0, 0, owned]
    b += [0, ghosts] if ghosts else [1]
    b += [0]  # constant_h 0.1
    b += array(1, positions if positions is not None else block())
    b += vel + h + kind + offsets + indices
    b += [len(attributes)]
    for a, name in attributes:
        b += a + [name]
    b += [colour] + ([0] if colour & 1 else [])  # colour by names[0] ("speed")
    return bytes(b + [mode, 0, 1])  # struct_size as init set it; render


seeds = {
    "block": frame(),
    "block_h64": frame(h=array(9, [val(0.1)] * 8)),
    "block_velocity_kind": frame(vel=array(1, [val(0.5)] * 24), kind=array(1, [0, 1, 2, 3] * 2),
                                 mode=1),
    # An attribute's array has a components byte (0: 1 component) before the strides byte.
    "block_attribute": frame(attributes=[([1, 0, 0] + [val(i / 8) for i in range(8)], 0)],
                             colour=1 | 2, mode=3),
    # Complete rows: particles 0 and 1 are 0.047 apart (h = 0.1), the others far from all.
    "pair_neighbours": frame(positions=[val(v) for v in (0, 0, 0, 3 / 64, 0, 0)] + [
        val(c) for k in range(6) for c in (0.5 * (k % 3) - 0.5, 1.0 if k >= 3 else -1.0, 0.5)],
        offsets=array(1, [0, 1, 2, 2, 2, 2, 2, 2, 2]), indices=array(1, [1, 0])),
    "block_ghosts": frame(owned=6, ghosts=2),
    "empty": frame(owned=0, positions=[]),
}
os.makedirs(here, exist_ok=True)
for name, data in seeds.items():
    with open(os.path.join(here, name), "wb") as f:
        f.write(data)
