#!/usr/bin/env python3
# Writes the small particle/mesh fixtures of the io tests and CLI tests (deterministic; run
# from anywhere: python3 tests/data/io/make_fixtures.py). Pure standard library.
import math
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))

# Five particles shared by the small VTK/PLY/CSV fixtures.
P = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.5, -2.25, 3.125)]
V = [(1.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, -3.0), (3.0, 4.0, 0.0), (0.5, 0.25, -0.125)]
H = [0.1, 0.2, 0.3, 0.4, 0.5]
K = [0, 1, 2, 3, 0]
RHO = [1000.0, 1001.5, 999.25, 1002.0, 998.0]
ID = [7, 8, 9, 10, 4000000000]  # unsigned_int beyond int32


def write(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join(HERE, name), mode) as f:
        f.write(data)


def fmt(x):
    return repr(float(x)) if not isinstance(x, int) else str(x)


def be(code, values):
    return struct.pack(">%d%s" % (len(values), code), *values)


def flat(vs):
    return [c for v in vs for c in v]


# --- VTK ASCII POLYDATA: VERTICES, SCALARS (with LOOKUP_TABLE), VECTORS, CELL_DATA skipped
def poly_ascii():
    n = len(P)
    s = "# vtk DataFile Version 3.0\npolydata ascii fixture\nASCII\nDATASET POLYDATA\n"
    s += "POINTS %d float\n" % n + "\n".join(" ".join(fmt(c) for c in p) for p in P) + "\n"
    s += "VERTICES 1 %d\n%d %s\n" % (n + 1, n, " ".join(str(i) for i in range(n)))
    s += "CELL_DATA 1\nSCALARS cellvalue float 1\nLOOKUP_TABLE default\n42\n"
    s += "POINT_DATA %d\n" % n
    s += "SCALARS h float\nLOOKUP_TABLE default\n" + " ".join(fmt(x) for x in H) + "\n"
    s += "SCALARS density double 1\nLOOKUP_TABLE default\n" + " ".join(fmt(x) for x in RHO) + "\n"
    s += "SCALARS kind int 1\nLOOKUP_TABLE default\n" + " ".join(str(x) for x in K) + "\n"
    s += "VECTORS velocity float\n" + "\n".join(" ".join(fmt(c) for c in v) for v in V) + "\n"
    return s


# --- VTK BINARY POLYDATA, double points, same arrays
def poly_binary():
    n = len(P)
    b = b"# vtk DataFile Version 3.0\npolydata binary fixture\nBINARY\nDATASET POLYDATA\n"
    b += b"POINTS %d double\n" % n + be("d", flat(P)) + b"\n"
    b += b"VERTICES 1 %d\n" % (n + 1) + be("i", [n] + list(range(n))) + b"\n"
    b += b"CELL_DATA 1\nSCALARS cellvalue float 1\nLOOKUP_TABLE default\n" + be("f", [42.0]) + b"\n"
    b += b"POINT_DATA %d\n" % n
    b += b"SCALARS h float\nLOOKUP_TABLE default\n" + be("f", H) + b"\n"
    b += b"SCALARS density double 1\nLOOKUP_TABLE default\n" + be("d", RHO) + b"\n"
    b += b"SCALARS kind int 1\nLOOKUP_TABLE default\n" + be("i", K) + b"\n"
    b += b"VECTORS velocity float\n" + be("f", flat(V)) + b"\n"
    return b


# --- VTK UNSTRUCTURED_GRID with CELLS/CELL_TYPES/CELL_DATA and a FIELD block (SPlisHSPlasH)
def ugrid_ascii():
    n = len(P)
    s = "# vtk DataFile Version 4.1\nugrid ascii fixture\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    s += "FIELD FieldData 1\nTIME 1 1 double\n2.5\n"
    s += "POINTS %d double\n" % n + "\n".join(" ".join(fmt(c) for c in p) for p in P) + "\n"
    s += "CELLS %d %d\n" % (n, 2 * n) + "\n".join("1 %d" % i for i in range(n)) + "\n"
    s += "CELL_TYPES %d\n" % n + "\n".join("1" for _ in range(n)) + "\n"
    s += "CELL_DATA %d\nFIELD FieldData 1\ncellid 1 %d int\n" % (n, n) + " ".join(str(i) for i in range(n)) + "\n"
    s += "POINT_DATA %d\nFIELD FieldData 3\n" % n
    s += "velocity 3 %d float\n" % n + " ".join(fmt(c) for c in flat(V)) + "\n"
    s += "id 1 %d unsigned_int\n" % n + " ".join(str(x) for x in ID) + "\n"
    s += "density 1 %d float\n" % n + " ".join(fmt(x) for x in RHO) + "\n"
    s += "SCALARS force float 3\nLOOKUP_TABLE default\n" + " ".join(fmt(c) for c in flat(V)) + "\n"
    return s


def ugrid_binary_parts():
    n = len(P)
    head = b"# vtk DataFile Version 4.1\nSPlisHSPlasH particle data (4.1)\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
    pts = b"POINTS %d float\n" % n + be("f", flat(P)) + b"\n"
    cells = b"CELLS %d %d\n" % (n, 2 * n) + be("i", flat([(1, i) for i in range(n)])) + b"\n"
    cells += b"CELL_TYPES %d\n" % n + be("i", [1] * n) + b"\n"
    cells += b"CELL_DATA %d\nSCALARS cellid int 1\nLOOKUP_TABLE default\n" % n + be("i", list(range(n))) + b"\n"
    pd = b"POINT_DATA %d\nFIELD FieldData 3\n" % n
    pd += b"velocity 3 %d float\n" % n + be("f", flat(V)) + b"\n"
    pd += b"id 1 %d unsigned_int\n" % n + be("I", ID) + b"\n"
    pd += b"density 1 %d float\n" % n + be("f", RHO) + b"\n"
    return head, pts, cells, pd


def ugrid_binary():
    return b"".join(ugrid_binary_parts())


# --- VTK 5.1 cells: OFFSETS / CONNECTIVITY vtktypeint64
def ugrid_v51_binary():
    n = len(P)
    b = b"# vtk DataFile Version 5.1\nvtk 5.1 fixture\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
    b += b"POINTS %d float\n" % n + be("f", flat(P)) + b"\n"
    b += b"CELLS %d %d\nOFFSETS vtktypeint64\n" % (n + 1, n) + be("q", list(range(n + 1))) + b"\n"
    b += b"CONNECTIVITY vtktypeint64\n" + be("q", list(range(n))) + b"\n"
    b += b"CELL_TYPES %d\n" % n + be("i", [1] * n) + b"\n"
    b += b"POINT_DATA %d\nVECTORS velocity double\n" % n + be("d", flat(V)) + b"\n"
    b += b"SCALARS h double 1\nLOOKUP_TABLE default\n" + be("d", H) + b"\n"
    return b


def ugrid_v51_ascii():
    n = len(P)
    s = "# vtk DataFile Version 5.1\nvtk 5.1 ascii fixture\nASCII\nDATASET UNSTRUCTURED_GRID\n"
    s += "POINTS %d float\n" % n + " ".join(fmt(c) for c in flat(P)) + "\n"
    s += "CELLS %d %d\nOFFSETS vtktypeint64\n%s\n" % (n + 1, n, " ".join(str(i) for i in range(n + 1)))
    s += "CONNECTIVITY vtktypeint64\n%s\n" % " ".join(str(i) for i in range(n))
    s += "CELL_TYPES %d\n%s\n" % (n, " ".join("1" for _ in range(n)))
    s += "POINT_DATA %d\nFIELD FieldData 1\nvelocity 3 %d float\n" % (n, n) + " ".join(fmt(c) for c in flat(V)) + "\n"
    s += "METADATA\nINFORMATION 0\n\n"
    s += "SCALARS h float\nLOOKUP_TABLE default\n" + " ".join(fmt(x) for x in H) + "\n"
    return s


# --- every VTK scalar type in a binary FIELD block
TYPES = [("char", "b", [-3, -2, 0, 1, 127]),
         ("unsigned_char", "B", [0, 1, 2, 200, 255]),
         ("short", "h", [-30000, -1, 0, 1, 30000]),
         ("unsigned_short", "H", [0, 1, 2, 60000, 65535]),
         ("int", "i", [-2000000000, -1, 0, 1, 2000000000]),
         ("unsigned_int", "I", [0, 1, 2, 3, 4000000000]),
         ("long", "q", [-5000000000, -1, 0, 1, 5000000000]),
         ("unsigned_long", "Q", [0, 1, 2, 3, 10000000000]),
         ("vtktypeint64", "q", [-7, -1, 0, 1, 7000000000]),
         ("vtktypeuint64", "Q", [0, 1, 2, 3, 8000000000]),
         ("float", "f", [-1.5, -0.25, 0.0, 0.5, 3.0e10]),
         ("double", "d", [-1.0e-300, -0.125, 0.0, 1.0 / 3.0, 1.0e300])]


def types_binary():
    n = len(P)
    b = b"# vtk DataFile Version 4.2\ntypes fixture\nBINARY\nDATASET POLYDATA\n"
    b += b"POINTS %d float\n" % n + be("f", flat(P)) + b"\n"
    b += b"POINT_DATA %d\nFIELD FieldData %d\n" % (n, len(TYPES))
    for name, code, vals in TYPES:
        b += b"a_%s 1 %d %s\n" % (name.encode(), n, name.encode()) + be(code, vals) + b"\n"
    return b


# --- PLY: ascii with a face element; binary little-endian with a list inside the vertex
# element; binary big-endian with doubles
def ply_ascii():
    n = len(P)
    s = "ply\nformat ascii 1.0\ncomment fixture\nelement vertex %d\n" % n
    s += "".join("property float %s\n" % c for c in ("x", "y", "z", "vx", "vy", "vz", "h"))
    s += "property uchar kind\nproperty double density\n"
    s += "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    for i in range(n):
        s += " ".join(fmt(c) for c in P[i] + V[i] + (H[i],)) + " %d %s\n" % (K[i], fmt(RHO[i]))
    s += "3 0 1 2\n"
    return s


def ply_binary_le():
    n = len(P)
    s = "ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % n
    s += "property float x\nproperty float y\nproperty float z\n"
    s += "property list uchar int extra\n"
    s += "property float velocity_x\nproperty float velocity_y\nproperty float velocity_z\n"
    s += "property float smoothing_length\nproperty int kind\nproperty float density\n"
    s += "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
    b = s.encode()
    for i in range(n):
        b += struct.pack("<3f", *P[i]) + struct.pack("<B%di" % i, i, *range(i))
        b += struct.pack("<4fif", *(V[i] + (H[i],)), K[i], RHO[i])
    b += struct.pack("<B3i", 3, 0, 1, 2) + struct.pack("<B4i", 4, 0, 1, 2, 3)
    return b


def ply_binary_be():
    n = len(P)
    s = "ply\nformat binary_big_endian 1.0\nelement material 1\nproperty uchar red\n"
    s += "element vertex %d\n" % n
    s += "".join("property double %s\n" % c for c in ("x", "y", "z", "vx", "vy", "vz", "hsml", "density"))
    s += "end_header\n"
    b = s.encode() + struct.pack(">B", 9)
    for i in range(n):
        b += struct.pack(">8d", *(P[i] + V[i] + (H[i], RHO[i])))
    return b


# --- CSV
def csv_plain():
    s = "x, y, z, vx, vy, vz, h, kind, pressure\n"
    for i in range(len(P)):
        s += ", ".join(fmt(c) for c in P[i] + V[i] + (H[i],)) + ", %d, %s\n" % (K[i], fmt(RHO[i] - 1000))
    return s


def csv_paraview():
    s = '"Points:0","Points:1","Points:2","Velocity:0","Velocity:1","Velocity:2","HSML","Density"\r\n'
    for i in range(len(P)):
        s += ",".join(fmt(c) for c in P[i] + V[i] + (H[i], RHO[i])) + "\r\n"
    return s


def csv_named():
    s = "# exported by a fixture\nposition_x,position_y,position_z,velocity_x,velocity_y,velocity_z,smoothing_length\n"
    for i in range(len(P)):
        s += ",".join(fmt(c) for c in P[i] + V[i] + (H[i],)) + "\n"
    return s


# --- the CLI block: a small SPlisHSPlasH-like frame (r = 0.008, spacing 2r), binary
def block():
    rng = random.Random(20261213)
    r = 0.008
    pts, vel, ids, rho = [], [], [], []
    for i in range(12):
        for j in range(14):
            for k in range(12):
                p = [(i + 0.5) * 2 * r, (j + 0.5) * 2 * r, (k + 0.5) * 2 * r]
                p = [c + rng.uniform(-0.05, 0.05) * r for c in p]
                pts.append(p)
                vel.append([0.3 * math.sin(6 * p[1]), -0.2 * p[1], 0.1 * math.cos(9 * p[0])])
                ids.append(len(ids))
                rho.append(1000.0 + rng.uniform(-5, 5) + 40.0 * (0.22 - p[1]))
    n = len(pts)
    b = b"# vtk DataFile Version 4.1\nSPlisHSPlasH particle data (4.1)\nBINARY\nDATASET UNSTRUCTURED_GRID\n"
    b += b"POINTS %d float\n" % n + be("f", flat(pts)) + b"\n"
    b += b"CELLS %d %d\n" % (n, 2 * n) + be("i", flat([(1, i) for i in range(n)])) + b"\n"
    b += b"CELL_TYPES %d\n" % n + be("i", [1] * n) + b"\n"
    b += b"POINT_DATA %d\nFIELD FieldData 3\n" % n
    b += b"velocity 3 %d float\n" % n + be("f", flat(vel)) + b"\n"
    b += b"id 1 %d unsigned_int\n" % n + be("I", ids) + b"\n"
    b += b"density 1 %d float\n" % n + be("f", rho) + b"\n"
    return b


def block_csv():
    # 512 particles with h in the file (h = 5 r), for the CLI path without --h.
    r = 0.01
    s = "x,y,z,h,temperature\n"
    for i in range(8):
        for j in range(8):
            for k in range(8):
                s += "%.4f,%.4f,%.4f,%.3f,%.2f\n" % ((i + 0.5) * 2 * r, (j + 0.5) * 2 * r, (k + 0.5) * 2 * r, 5 * r, 20 + i)
    return s


def main():
    write("poly_ascii.vtk", poly_ascii())
    write("poly_binary.vtk", poly_binary())
    with open(os.path.join(HERE, "poly_ascii_crlf.vtk"), "wb") as f:
        f.write(poly_ascii().replace("\n", "\r\n").encode())
    write("ugrid_ascii.vtk", ugrid_ascii())
    write("ugrid_binary.vtk", ugrid_binary())
    write("ugrid_v51_binary.vtk", ugrid_v51_binary())
    write("ugrid_v51_ascii.vtk", ugrid_v51_ascii())
    write("types_binary.vtk", types_binary())
    write("points_ascii.ply", ply_ascii())
    write("points_le.ply", ply_binary_le())
    write("points_be.ply", ply_binary_be())
    write("points.csv", csv_plain())
    write("paraview.csv", csv_paraview())
    write("named.csv", csv_named())
    write("block.vtk", block())
    write("block_h.csv", block_csv())
    write("points.xyz", "0 0 0\n1 1 1\n")
    write("quad.obj", "# a triangle, a quad and a pentagon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
          "vt 0 0\nvn 0 0 1\nf 1 2 3\nf 1/1/1 2/1/1 3/1/1 4/1/1\n"
          "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nv 0.5 1.5 1\nf -5//1 -4//1 -3//1 -2//1 -1//1\n")
    # Broken inputs.
    head, pts, cells, pd = ugrid_binary_parts()
    write("bad_truncated_points.vtk", head + pts[: len(pts) // 2])
    write("bad_truncated_field.vtk", (head + pts + cells + pd)[:-7])
    write("bad_mismatch_pointdata.vtk", (head + pts + cells + pd).replace(b"POINT_DATA 5", b"POINT_DATA 4"))
    write("bad_mismatch_field.vtk", (head + pts + cells + pd).replace(b"density 1 5 float", b"density 1 4 float"))
    write("bad_header.vtk", "# not a vtk file\nhello\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n")
    write("bad_format.vtk", "# vtk DataFile Version 3.0\nt\nBINARI\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n")
    write("bad_type.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 1 quaternion\n0 0 0\n")
    write("bad_dataset.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n")
    write("bad_number.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0 0 1 x 1\n")
    write("bad_ascii_short.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 1 1\n")
    write("bad_nan.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0\n1 nan 1\n2 2 2\n"
          "POINT_DATA 3\nSCALARS h float\nLOOKUP_TABLE default\n0.1 0.1 0.1\n")
    write("bad_h_zero.csv", "x,y,z,h\n0,0,0,0.1\n1,0,0,0\n")
    write("bad_row.csv", "x,y,z,h\n0,0,0,0.1\n1,0,0\n")
    write("bad_value.csv", "x,y,z\n0,0,0\n1,abc,0\n")
    write("bad_noposition.csv", "a,b,c\n0,0,0\n")
    write("bad_header.csv", "1,2,3\n4,5,6\n")
    write("empty.vtk", "# vtk DataFile Version 3.0\nempty\nASCII\nDATASET POLYDATA\nPOINTS 0 float\n")
    write("empty.csv", "x,y,z,h\n")
    write("bad_truncated.ply", ply_binary_le()[:-20])
    write("bad_header.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nwhat is this\nend_header\n0\n")
    write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")


if __name__ == "__main__":
    main()
