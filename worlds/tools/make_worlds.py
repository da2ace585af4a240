#!/usr/bin/env python3
"""Writes the image worlds shipped in worlds/ (standard library only).

    python3 worlds/tools/make_worlds.py [OUT_DIR]     (default: worlds/)

Writes office.png, corridor.png, hexagon_pillars.png, crossroads.png,
ros_example.pgm and
ros_example.yaml. The
outputs are committed, so nobody needs to run this to use them; rerun it
after editing a layout below. Layouts are in metres in the map frame: (0, 0)
is the image's bottom-left corner, x to the right, y up; the .ini files place
that corner in the world with origin_x_m / origin_y_m. Pixels are 8-bit grey:
0 (black) = wall, 255 (white) = free, as MRPT's loadFromBitmap reads them
(P(free) = grey / 255).

ros_example.gridmap.gz (the same map in MRPT's serialised format) is written
by MRPT itself, not by this script: see worlds/README.md.
"""
import os
import struct
import sys
import zlib

FREE, WALL, UNKNOWN = 255, 0, 205


class Canvas:
    """A grey image addressed in metres from its bottom-left corner."""

    def __init__(self, width_m, height_m, res_m, fill=FREE):
        self.res = res_m
        self.w = round(width_m / res_m)
        self.h = round(height_m / res_m)
        self.px = [[fill] * self.w for _ in range(self.h)]  # row 0 = bottom

    def rect(self, x0, y0, x1, y1, value=WALL):
        """Fills the cells of [x0, x1] x [y0, y1] (m), edges rounded to cells."""
        i0, i1 = round(x0 / self.res), round(x1 / self.res)
        j0, j1 = round(y0 / self.res), round(y1 / self.res)
        for j in range(max(0, j0), min(self.h, j1)):
            row = self.px[j]
            for i in range(max(0, i0), min(self.w, i1)):
                row[i] = value

    def rows_top_down(self):
        return [bytes(r) for r in reversed(self.px)]


def write_png(path, canvas):
    """8-bit greyscale, non-interlaced PNG."""
    raw = b"".join(b"\x00" + r for r in canvas.rows_top_down())

    def chunk(tag, data):
        crc = zlib.crc32(tag + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", canvas.w, canvas.h, 8, 0, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) +
                chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def write_pgm(path, canvas):
    """Binary PGM (P5), as ROS map_saver writes."""
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (canvas.w, canvas.h))
        f.write(b"".join(canvas.rows_top_down()))


def office():
    """20 m x 15 m: a 2.8 m corridor across the middle, four rooms south of
    it, three north; every door is at least 1.0 m wide."""
    c = Canvas(20.0, 15.0, 0.05)
    t = 0.2  # outer wall thickness
    c.rect(0, 0, 20, t)
    c.rect(0, 15 - t, 20, 15)
    c.rect(0, 0, t, 15)
    c.rect(20 - t, 0, 20, 15)
    # Corridor walls (y 5.9-6.1 and 8.9-9.1) with their doors (x ranges).
    south_doors = [(2.0, 3.2), (7.0, 8.2), (12.0, 13.2), (17.0, 18.2)]
    north_doors = [(3.0, 4.5), (10.5, 11.7), (16.5, 17.7)]
    for y0, doors in ((5.9, south_doors), (8.9, north_doors)):
        x = 0.0
        for d0, d1 in doors:
            c.rect(x, y0, d0, y0 + 0.2)
            x = d1
        c.rect(x, y0, 20, y0 + 0.2)
    # South partitions at x = 5, 10, 15; a 1.0 m door between rooms 2 and 3.
    for x in (5.0, 10.0, 15.0):
        c.rect(x - 0.1, 0, x + 0.1, 6.0)
    c.rect(9.9, 2.0, 10.1, 3.0, FREE)
    # North partitions at x = 8, 14; a 1.2 m door between rooms B and C.
    for x in (8.0, 14.0):
        c.rect(x - 0.1, 9.0, x + 0.1, 15.0)
    c.rect(13.9, 11.5, 14.1, 12.7, FREE)
    # Furniture: open-plan desks in room A, a cabinet in room 1, a column in
    # room 4, a table in room C, a pillar in the corridor (1.2 m each side).
    for x0 in (1.0, 4.6):
        for y0 in (10.8, 12.8):
            c.rect(x0, y0, x0 + 1.6, y0 + 0.8)
    c.rect(0.2, 4.5, 1.2, 5.9)
    c.rect(17.3, 2.3, 17.8, 2.8)
    c.rect(17.6, 12.4, 18.8, 13.6)
    c.rect(9.8, 7.3, 10.2, 7.7)
    return c


def corridor():
    """36 m x 3 m, closed at both ends, with boxes and pillars that always
    leave at least 1.1 m free across, from 4 m to 27.3 m; the last 8.6 m
    are free (where a formation forms up again after the clutter)."""
    c = Canvas(36.0, 3.0, 0.05)
    w = 0.1
    c.rect(0, 0, 36, w)
    c.rect(0, 3 - w, 36, 3)
    c.rect(0, 0, w, 3)
    c.rect(36 - w, 0, 36, 3)
    clutter = [
        (4.0, 0.1, 4.6, 0.9),      # box against the south wall
        (8.0, 1.3, 8.4, 1.7),      # pillar in the middle
        (12.0, 2.0, 13.0, 2.9),    # box against the north wall
        (16.0, 0.1, 16.5, 0.6),    # two small boxes, staggered
        (16.8, 2.4, 17.3, 2.9),
        (20.0, 0.1, 20.5, 1.0),    # pillar on the south side
        (24.0, 1.9, 25.0, 2.9),    # box against the north wall
        (27.0, 1.35, 27.3, 1.65),  # thin pillar in the middle
    ]
    for r in clutter:
        c.rect(*r)
    return c


def ros_example():
    """A 4 m x 3 m room as ROS map_saver writes it: unknown (205) outside the
    walls, free 254 inside, walls 0, one box."""
    c = Canvas(4.0, 3.0, 0.05, fill=UNKNOWN)
    c.rect(0.25, 0.25, 3.75, 2.75, WALL)
    c.rect(0.35, 0.35, 3.65, 2.65, 254)
    c.rect(2.5, 1.0, 3.0, 1.5, WALL)
    return c


def hexagon_pillars():
    """A hexagonal arena with a 3 x 3 grid of round pillars, after the
    layout of the TurtleBot3 simulation world (ROBOTIS): a regular hexagon
    5 m across its flats (corners left and right), pillars of 0.15 m
    radius 1.1 m apart, centred. Approximate dimensions, our own drawing,
    not a copy of any model file. 6 m x 6 m at 2 cm."""
    import math
    size, res = 6.0, 0.02
    c = Canvas(size, size, res)
    cx = cy = size / 2
    apothem = 2.5  # the inner face; everything beyond is wall

    def hex_dist(x, y):
        # Distance from the centre in the hexagon's own norm (= apothem on
        # the face); flats at top and bottom, corners left and right.
        dx, dy = abs(x - cx), abs(y - cy)
        return max(dy, (math.sqrt(3) * dx + dy) / 2)

    for j in range(c.h):
        y = (j + 0.5) * res
        row = c.px[j]
        for i in range(c.w):
            x = (i + 0.5) * res
            if hex_dist(x, y) >= apothem:
                row[i] = WALL
            for px in (-1.1, 0.0, 1.1):
                for py in (-1.1, 0.0, 1.1):
                    if (x - cx - px) ** 2 + (y - cy - py) ** 2 <= 0.15 ** 2:
                        row[i] = WALL
    return c


ROS_YAML = """\
image: ros_example.pgm
resolution: 0.05
origin: [-2.0, -1.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
"""


def crossroads():
    """Two 4 m corridors crossing at right angles: a plus sign 20 m x 20 m.

    Map frame (0, 0) = W (-10, -10). Free: |y| < 2 (the east-west road) and
    |x| < 2 (the north-south road); the four corner blocks are walls, so the
    only place the roads meet is the 4 m x 4 m square at the W origin.
    """
    c = Canvas(20.0, 20.0, 0.05, fill=WALL)
    c.rect(0.0, 8.0, 20.0, 12.0, FREE)
    c.rect(8.0, 0.0, 12.0, 20.0, FREE)
    return c


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(here)
    os.makedirs(out, exist_ok=True)
    write_png(os.path.join(out, "office.png"), office())
    write_png(os.path.join(out, "corridor.png"), corridor())
    write_png(os.path.join(out, "hexagon_pillars.png"), hexagon_pillars())
    write_png(os.path.join(out, "crossroads.png"), crossroads())
    write_pgm(os.path.join(out, "ros_example.pgm"), ros_example())
    with open(os.path.join(out, "ros_example.yaml"), "w") as f:
        f.write(ROS_YAML)
    print("wrote office.png, corridor.png, hexagon_pillars.png, crossroads.png, "
          "ros_example.pgm, ros_example.yaml "
          "to", out)


if __name__ == "__main__":
    main()
