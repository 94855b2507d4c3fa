#!/usr/bin/python3
"""Writes the reference shells in data/shells/ (deterministic; metres).

    /usr/bin/python3 scripts/make_shells.py [--out data/shells]

Each is a closed, 2-manifold, outward-oriented triangle shell (right-hand rule
on (v0, v1, v2) gives the outward normal); tests/shared/mesh/test_shell.cpp
checks that they read and validate, and their areas and volumes:

  cube.stl     ASCII STL, 20 mm edge, centred at the origin            V = a^3
  sphere.obj   OBJ, icosphere of radius 10 mm, 3 subdivisions (1280 faces),
               vertices on the sphere                                  V -> 4/3 pi r^3
  torus.off    OFF, R = 12 mm, r = 5 mm, 48 x 24 quads split in two (genus 1)
  bracket.stl  binary STL, L profile 60 x 40 mm with 10 mm legs in the x-z
               plane, extruded 20 mm along y (non-convex)          V = 18000 mm^3
  cup.stl      binary STL, thin-walled open cup 30 x 30 x 20 mm, 1 mm walls
               and bottom (non-convex, thin)                       V = 3104 mm^3

Pure Python (no numpy) so that the output depends only on IEEE doubles.
"""

import argparse
import math
import os
import struct

MM = 1e-3


def cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def sub(u, v):
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


def unit_normal(p, q, r):
    n = cross(sub(q, p), sub(r, p))
    length = math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
    return tuple(c / length for c in n)


def box_cells_boundary(xs, ys, zs, filled):
    """Boundary of a union of grid cells as outward triangles.

    xs, ys, zs are the grid lines; filled(i, j, k) says whether cell
    [xs[i], xs[i+1]] x ... is solid. A quad is emitted where a solid cell meets
    an empty one (or the outside), with its normal pointing to the empty side;
    the grid is conforming, so the result is closed without T-junctions.
    """
    nx, ny, nz = len(xs) - 1, len(ys) - 1, len(zs) - 1

    def solid(i, j, k):
        return 0 <= i < nx and 0 <= j < ny and 0 <= k < nz and filled(i, j, k)

    index = {}
    vertices = []
    triangles = []

    def vid(i, j, k):
        key = (i, j, k)
        if key not in index:
            index[key] = len(vertices)
            vertices.append((xs[i], ys[j], zs[k]))
        return index[key]

    def quad(a, b, c, d):  # counter-clockwise seen from outside
        triangles.append((a, b, c))
        triangles.append((a, c, d))

    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                if not solid(i, j, k):
                    continue
                if not solid(i - 1, j, k):
                    quad(vid(i, j, k), vid(i, j, k + 1), vid(i, j + 1, k + 1), vid(i, j + 1, k))
                if not solid(i + 1, j, k):
                    quad(vid(i + 1, j, k), vid(i + 1, j + 1, k), vid(i + 1, j + 1, k + 1),
                         vid(i + 1, j, k + 1))
                if not solid(i, j - 1, k):
                    quad(vid(i, j, k), vid(i + 1, j, k), vid(i + 1, j, k + 1), vid(i, j, k + 1))
                if not solid(i, j + 1, k):
                    quad(vid(i, j + 1, k), vid(i, j + 1, k + 1), vid(i + 1, j + 1, k + 1),
                         vid(i + 1, j + 1, k))
                if not solid(i, j, k - 1):
                    quad(vid(i, j, k), vid(i, j + 1, k), vid(i + 1, j + 1, k), vid(i + 1, j, k))
                if not solid(i, j, k + 1):
                    quad(vid(i, j, k + 1), vid(i + 1, j, k + 1), vid(i + 1, j + 1, k + 1),
                         vid(i, j + 1, k + 1))
    return vertices, triangles


def cube(edge):
    h = edge / 2
    return box_cells_boundary([-h, h], [-h, h], [-h, h], lambda i, j, k: True)


def bracket():
    # Profile in x-z: the 60 mm leg along x, the 40 mm leg along z, both 10 mm thick.
    xs = [0.0, 10 * MM, 60 * MM]
    zs = [0.0, 10 * MM, 40 * MM]
    ys = [0.0, 20 * MM]
    return box_cells_boundary(xs, ys, zs, lambda i, j, k: i == 0 or k == 0)


def cup():
    xs = [0.0, 1 * MM, 29 * MM, 30 * MM]
    zs = [0.0, 1 * MM, 20 * MM]
    return box_cells_boundary(xs, xs, zs, lambda i, j, k: not (i == 1 and j == 1 and k == 1))


def icosphere(radius, subdivisions):
    t = (1 + math.sqrt(5)) / 2
    base = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
            (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]

    def project(p):
        n = math.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)
        return tuple(radius * c / n for c in p)

    vertices = [project(p) for p in base]
    for _ in range(subdivisions):
        midpoint = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                pa, pb = vertices[a], vertices[b]
                vertices.append(project(tuple((pa[i] + pb[i]) / 2 for i in range(3))))
                midpoint[key] = len(vertices) - 1
            return midpoint[key]

        refined = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = refined
    return vertices, faces


def torus(major, minor, n_major, n_minor):
    vertices = []
    for i in range(n_major):
        u = 2 * math.pi * i / n_major
        for j in range(n_minor):
            v = 2 * math.pi * j / n_minor
            rho = major + minor * math.cos(v)
            vertices.append((rho * math.cos(u), rho * math.sin(u), minor * math.sin(v)))
    triangles = []
    for i in range(n_major):
        for j in range(n_minor):
            a = i * n_minor + j
            b = ((i + 1) % n_major) * n_minor + j
            c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
            d = i * n_minor + (j + 1) % n_minor
            # d/du x d/dv points outward from the tube, so (a, b, c) is outward.
            triangles += [(a, b, c), (a, c, d)]
    return vertices, triangles


def fmt(x):
    return repr(float(x))


def write_ascii_stl(path, name, vertices, triangles):
    with open(path, "w", newline="\n") as f:
        f.write(f"solid {name}\n")
        for t in triangles:
            p, q, r = (vertices[i] for i in t)
            n = unit_normal(p, q, r)
            f.write(f"  facet normal {' '.join(fmt(c) for c in n)}\n    outer loop\n")
            for v in (p, q, r):
                f.write(f"      vertex {' '.join(fmt(c) for c in v)}\n")
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def write_binary_stl(path, name, vertices, triangles):
    header = f"fdem reference shell {name} (metres)".encode().ljust(80, b" ")
    with open(path, "wb") as f:
        f.write(header)
        f.write(struct.pack("<I", len(triangles)))
        for t in triangles:
            p, q, r = (vertices[i] for i in t)
            f.write(struct.pack("<12fH", *unit_normal(p, q, r), *p, *q, *r, 0))


def write_obj(path, name, vertices, triangles):
    with open(path, "w", newline="\n") as f:
        f.write(f"# fdem reference shell {name} (metres)\no {name}\n")
        for v in vertices:
            f.write(f"v {' '.join(fmt(c) for c in v)}\n")
        for t in triangles:
            f.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")


def write_off(path, name, vertices, triangles):
    with open(path, "w", newline="\n") as f:
        f.write(f"OFF\n# fdem reference shell {name} (metres)\n")
        f.write(f"{len(vertices)} {len(triangles)} 0\n")
        for v in vertices:
            f.write(f"{' '.join(fmt(c) for c in v)}\n")
        for t in triangles:
            f.write(f"3 {t[0]} {t[1]} {t[2]}\n")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(here, "..", "data", "shells"))
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)

    shells = [
        ("cube.stl", write_ascii_stl, cube(20 * MM)),
        ("sphere.obj", write_obj, icosphere(10 * MM, 3)),
        ("torus.off", write_off, torus(12 * MM, 5 * MM, 48, 24)),
        ("bracket.stl", write_binary_stl, bracket()),
        ("cup.stl", write_binary_stl, cup()),
    ]
    for file_name, writer, (vertices, triangles) in shells:
        path = os.path.normpath(os.path.join(args.out, file_name))
        writer(path, os.path.splitext(file_name)[0], vertices, triangles)
        print(f"{path}: {len(vertices)} vertices, {len(triangles)} triangles, "
              f"{os.path.getsize(path)} bytes")


if __name__ == "__main__":
    main()
