#!/usr/bin/env python3
"""Write the two hard planar star worlds of tests/data/worlds (made up for natmo).

    python3 scripts/gen_hard_worlds.py tests/data/worlds

hard_mixed: ten obstacles of four kinds (rotated boxes, ellipses, convex polygons and
non-convex star polygons) placed at random in a disk of radius 10, with 0.5 between the
bounding circles of any two and between each and the wall. six_ellipses: six thin 6:1
ellipses in the same disk, with the same clearance. Both were the worlds on which the
analytic switches of the purging map fail to certify (issue 23); the default (compact
switches) certifies them. The output depends only on the seeds below.
"""

import math
import random
import sys

RADIUS = 10.0
GAP = 0.5


def place(rng, radius, placed, dest):
    """A centre for a bounding circle of `radius`, clear of those placed and the destination."""
    for _ in range(100000):
        r = math.sqrt(rng.random()) * (RADIUS - GAP - radius)
        a = rng.uniform(0.0, 2.0 * math.pi)
        c = (r * math.cos(a), r * math.sin(a))
        if math.dist(c, dest) < radius + 1.0:
            continue
        if all(math.dist(c, p) >= radius + q + GAP for p, q in placed):
            return c
    raise SystemExit("could not place an obstacle; change the seed")


def fmt(x):
    return f"{x:.4f}".rstrip("0").rstrip(".") if "." in f"{x:.4f}" else f"{x}"


def vec(v):
    return "[" + ", ".join(fmt(x) for x in v) + "]"


def mixed(rng):
    dest = (-7.5, 1.0)
    kinds = ["cuboid", "ellipse", "polygon", "star"]
    placed, out = [], []
    for i in range(10):
        kind = kinds[i % 4]
        ang = rng.uniform(-math.pi, math.pi)
        if kind == "cuboid":
            he = (rng.uniform(0.6, 1.5), rng.uniform(0.25, 0.6))
            c = place(rng, math.hypot(*he), placed, dest)
            placed.append((c, math.hypot(*he)))
            out.append(
                f'shape = "cuboid"\ncenter = {vec(c)}\nhalf_extents = {vec(he)}\nangle = {fmt(ang)}'
            )
        elif kind == "ellipse":
            ax = (rng.uniform(0.8, 1.6), rng.uniform(0.3, 0.7))
            c = place(rng, ax[0], placed, dest)
            placed.append((c, ax[0]))
            out.append(
                f'shape = "ellipse"\ncenter = {vec(c)}\nsemi_axes = {vec(ax)}\nangle = {fmt(ang)}'
            )
        else:
            n = rng.randint(5, 7)
            if kind == "polygon":
                radii = [rng.uniform(0.7, 1.2) for _ in range(n)]
                angles = sorted(rng.uniform(0, 2 * math.pi) for _ in range(n))
                # A convex polygon: the hull of points on a circle of the mean radius.
                rr = sum(radii) / n
                radii = [rr] * n
            else:
                angles, radii = [], []
                for j in range(n):
                    angles += [ang + 2 * math.pi * j / n, ang + 2 * math.pi * (j + 0.5) / n]
                    radii += [rng.uniform(1.0, 1.4), rng.uniform(0.45, 0.6)]
            rmax = max(radii)
            c = place(rng, rmax, placed, dest)
            placed.append((c, rmax))
            verts = ", ".join(
                vec((c[0] + r * math.cos(a), c[1] + r * math.sin(a)))
                for a, r in zip(angles, radii)
            )
            out.append(f'shape = "polygon"\nvertices = [{verts}]\ncenter = {vec(c)}')
    return dest, out


def ellipses(rng):
    dest = (0.0, -8.0)
    placed, out = [], []
    for _ in range(6):
        a = rng.uniform(1.8, 2.6)
        c = place(rng, a, placed, dest)
        placed.append((c, a))
        ang = rng.uniform(-math.pi, math.pi)
        out.append(
            f'shape = "ellipse"\ncenter = {vec(c)}\nsemi_axes = {vec((a, a / 6.0))}\nangle = {fmt(ang)}'
        )
    return dest, out


def write(path, name, about, dest, obstacles):
    with open(path, "w") as f:
        f.write(about)
        f.write(f'\nname = "{name}"\ndim = 2\ndestination = {vec(dest)}\n\n')
        f.write('[workspace]\nshape = "ball"\ncenter = [0.0, 0.0]\nradius = 10.0\n')
        for i, body in enumerate(obstacles):
            f.write(f'\n[[obstacles]]\nname = "o{i}"\n{body}\n')


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "tests/data/worlds"
    head = (
        "# Written by scripts/gen_hard_worlds.py (made up for natmo, no outside source).\n"
        "# {0} in a disk of radius 10,\n"
        "# 0.5 between bounding circles and from the wall. With the analytic switches of the\n"
        "# purging map natmo does not certify it; with the default (compact switches)\n"
        "# `natmo check` proves its navigation function.\n"
    )
    dest, obs = mixed(random.Random(3))
    write(f"{out}/hard_mixed.toml", "hard_mixed",
          head.format("Ten boxes, ellipses, convex and star polygons"), dest, obs)
    dest, obs = ellipses(random.Random(0))
    write(f"{out}/six_ellipses.toml", "six_ellipses",
          head.format("Six thin 6:1 ellipses"), dest, obs)


if __name__ == "__main__":
    main()
