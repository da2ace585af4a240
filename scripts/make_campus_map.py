#!/usr/bin/env python3
"""Writes worlds/campus.pgm and worlds/campus.ini, a 64 m x 64 m building
floor (standard library only).

    python3 scripts/make_campus_map.py [OUT_DIR]     (default: worlds/)

The map is for localization and formation tests on a large occupancy grid:
corridors of 2-4 m, rooms from 4 m x 4 m to 12 m x 9.6 m, every doorway
2 m wide (a column of Burgers passes), a 2 m passage, pillars and furniture
in the large rooms, and doors, crossings or pilasters every few metres
along every corridor (a particle filter on a 3.5 m laser cannot localize
along a long featureless corridor). worlds/campus.ini places it in W.

Output: binary PGM (P5), 1280 x 1280 pixels of 0.05 m, 8-bit grey:
0 = wall, 254 = free (P(free) = grey / 255, MRPT's loadFromBitmap). The
output is deterministic: the layout below is a fixed list, no randomness.

Coordinates are in metres in the world frame W of campus.ini: the image's
bottom-left corner is at (-32, -32), so the map spans x, y in [-32, 32],
centred on (0, 0); x east, y north.

Layout (W, faces of the walls):
  outer wall       0.3 m thick, the map's edge (free inside |x|, |y| < 31.7)
  C1 main corridor E-W, y -1.5..1.5 (3 m), the whole width
  C2 main corridor N-S, x -2..2 (4 m), the whole height
  C3 corridor      E-W, y 10.1..13.1 (3 m), north
  C6 corridor      E-W, y -13.7..-10.1 (3.6 m), south
  P  passage       N-S, x 8.2..10.2 (2 m), y 13.3..21.9, from C3 through the
                   north-east room row into hall B (x 2.2..12, y 22.1..31.7)
  six rows of rooms (N1, N2, N3 north of C1, S1, S2, S3 south of it), each
  split by partitions into rooms of 4-12 m; interior walls are 0.2 m thick.
"""
import argparse
import os
import sys

RES = 0.05           # m per pixel
X0 = Y0 = -32.0      # W of the image's bottom-left corner
SIZE = 64.0          # m, square
FREE, WALL = 254, 0
T_IN = 0.2           # interior wall thickness
T_OUT = 0.3          # outer wall thickness
DOOR = 2.0           # every doorway
E = 31.7             # inner face of the outer wall (|x|, |y|)


class Canvas:
    """An 8-bit grey image addressed in W metres; row 0 is the bottom."""

    def __init__(self):
        self.n = round(SIZE / RES)
        self.px = [bytearray([FREE]) * self.n for _ in range(self.n)]

    def rect(self, x0, y0, x1, y1, value=WALL):
        """Fills [x0, x1] x [y0, y1] (W, m), edges rounded to pixel edges."""
        i0, i1 = sorted((round((x0 - X0) / RES), round((x1 - X0) / RES)))
        j0, j1 = sorted((round((y0 - Y0) / RES), round((y1 - Y0) / RES)))
        i0, i1 = max(0, i0), min(self.n, i1)
        for j in range(max(0, j0), min(self.n, j1)):
            self.px[j][i0:i1] = bytes([value]) * max(0, i1 - i0)

    def write_pgm(self, path):
        with open(path, "wb") as f:
            f.write(b"P5\n%d %d\n255\n" % (self.n, self.n))
            for row in reversed(self.px):
                f.write(row)


def spans(a, b, gaps):
    """The pieces of [a, b] left after removing the openings `gaps`
    (centre positions of DOOR-wide doors, or (centre, width) pairs)."""
    cuts = []
    for g in gaps:
        c, w = g if isinstance(g, tuple) else (g, DOOR)
        cuts.append((c - w / 2, c + w / 2))
    cuts.sort()
    out, x = [], a
    for c0, c1 in cuts:
        if c0 > x:
            out.append((x, min(c0, b)))
        x = max(x, c1)
    if x < b:
        out.append((x, b))
    return out


def hwall(c, y, x0, x1, doors=(), t=T_IN):
    """A wall along x centred on y, from x0 to x1, with doors (x centres)."""
    for a, b in spans(x0, x1, doors):
        c.rect(a, y - t / 2, b, y + t / 2)


def vwall(c, x, y0, y1, doors=(), t=T_IN):
    """A wall along y centred on x, from y0 to y1, with doors (y centres)."""
    for a, b in spans(y0, y1, doors):
        c.rect(x - t / 2, a, x + t / 2, b)


def block(c, cx, cy, w, h):
    """A free-standing block (pillar, table, cabinet) of w x h about (cx, cy)."""
    c.rect(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)


def pilaster(c, x, y_face, side, w=0.4, depth=0.3):
    """A column set in a corridor wall: w wide along the wall, standing
    `depth` out of the face at y_face into the corridor (side +1: the
    corridor is north of the face, -1: south)."""
    c.rect(x - w / 2, y_face, x + w / 2, y_face + side * depth)


def campus():
    c = Canvas()
    # Outer wall, the edge of the map.
    c.rect(-32, -32, 32, -E)
    c.rect(-32, E, 32, 32)
    c.rect(-32, -32, -E, 32)
    c.rect(E, -32, 32, 32)

    # Long E-W walls: (centre y, doors west of C2, doors east of C2). Those
    # bounding a corridor that crosses C2 stop at C2's faces (x = +-2);
    # the row partitions at y = +-22 stop at C2's walls.
    # The passage P (x 8.2..10.2) opens the full 2 m in C3's north wall and
    # in the N2/N3 wall.
    crossing = [
        (1.6, [-28.0, -15.0, -9.0, -4.6], [4.1, 8.0, 14.0, 20.0, 24.5]),
        (-1.6, [-25.0, -19.0, -14.0, -8.5, -4.1], [6.0, 10.0, 17.0, 22.0, 27.0]),
        (10.0, [-26.0, -17.0, -5.0], [4.1, 11.0, 28.0]),
        (13.2, [-27.0, -21.5, -12.0, -6.0], [5.0, 9.2, 14.0, 18.5, 23.5, 29.0]),
        (-10.0, [-29.0, -12.0, -4.1], [5.0, 20.0, 29.5]),
        (-13.8, [-29.0, -24.0, -17.0, -10.0, -5.0], [7.5, 13.0, 19.0, 25.0]),
    ]
    for y, west, east in crossing:
        hwall(c, y, -E, -2.0, west)
        hwall(c, y, 2.0, E, east)
    hwall(c, 22.0, -E, -2.1, [-20.0, -12.0])
    hwall(c, 22.0, 2.1, E, [9.2, 22.0])
    hwall(c, -22.0, -E, -2.1, [-28.0, -14.0])
    hwall(c, -22.0, 2.1, E, [6.0, 20.0, 27.0])

    # C2's walls (x = +-2.1), open where C1, C3 and C6 cross, with doors
    # into the rooms beside C2 (y centres).
    for x, doors in ((-2.1, [26.0, 17.5, 6.0, -3.7, -18.0, -27.0]),
                     (2.1, [28.5, 19.0, 3.75, -6.0, -17.0, -25.0])):
        vwall(c, x, 13.1, E, [d for d in doors if d > 13.1])
        vwall(c, x, 1.5, 10.1, [d for d in doors if 1.5 < d < 10.1])
        vwall(c, x, -10.1, -1.5, [d for d in doors if -10.1 < d < -1.5])
        vwall(c, x, -E, -13.7, [d for d in doors if d < -13.7])

    # Partitions between the rooms of each row: (x, y from, y to, doors).
    partitions = [
        # N1 (y 1.6..10): rooms of 5, 6, 8, 10.6 m west; 4, 10, 6, 9.6 m east.
        (-7.1, 1.6, 10.0, []), (-13.1, 1.6, 10.0, []), (-21.1, 1.6, 10.0, [5.0]),
        (6.1, 1.6, 10.0, []), (16.1, 1.6, 10.0, [7.5]), (22.1, 1.6, 10.0, []),
        # N2 (y 13.2..22): 7, 8, 6, 8.6 m west; 6 m, P, 5.8, 10, 5.6 m east.
        (-9.1, 13.2, 22.0, []), (-17.1, 13.2, 22.0, [19.0]), (-23.1, 13.2, 22.0, []),
        (8.1, 13.2, 22.0, []), (10.3, 13.2, 22.0, [17.6]),  # P's walls
        (16.1, 13.2, 22.0, []), (26.1, 13.2, 22.0, [16.0]),
        # N3 (y 22..31.7): halls of 12, 12 m and a 5.6 m room west;
        # hall B (10 m), room C (8 m), 11.6 m east, in a row of doors.
        (-14.1, 22.0, E, [28.0]), (-26.1, 22.0, E, [25.0]),
        (12.1, 22.0, E, [27.0]), (20.1, 22.0, E, [25.0]),
        # S1 (y -10..-1.6): 4, 10, 6, 9.6 m west; 6, 6, 10, 7.6 m east.
        (-6.1, -10.0, -1.6, []), (-16.1, -10.0, -1.6, [-6.0]), (-22.1, -10.0, -1.6, []),
        (8.1, -10.0, -1.6, []), (14.1, -10.0, -1.6, []), (24.1, -10.0, -1.6, [-4.5]),
        # S2 (y -22..-13.8): 10, 8, 11.6 m west; 8, 6, 6, 9.6 m east.
        (-12.1, -22.0, -13.8, []), (-20.1, -22.0, -13.8, []),
        (10.1, -22.0, -13.8, []), (16.1, -22.0, -13.8, [-18.5]), (22.1, -22.0, -13.8, []),
        # S3 (y -31.7..-22): 6, 10, 7, 6.6 m west; hall of 12, 8, 9.6 m east.
        (-8.1, -E, -22.0, [-26.0]), (-18.1, -E, -22.0, []), (-25.1, -E, -22.0, [-28.5]),
        (14.1, -E, -22.0, [-27.0]), (22.1, -E, -22.0, []),
    ]
    for x, y0, y1, doors in partitions:
        vwall(c, x, y0, y1, doors)

    # Small offices: the 4 m rooms beside C2 split in two, ~4 m x 4 m each
    # (one opening on C1, one on C3 / C6, one more on C2).
    hwall(c, 5.9, 2.1, 6.1)
    hwall(c, -5.8, -6.1, -2.1)

    # Niches in long wall stretches without doors: pilasters 0.4 m wide,
    # 0.3 m out of the wall face.
    pilaster(c, -20.5, -10.1, -1)  # C6 north face, between doors -24 / -17
    pilaster(c, 10.3, -10.1, -1)   # C6 north face
    pilaster(c, 16.0, -10.1, -1)   # C6 north face
    for y in (23.0, 30.0, -20.5, -29.5):  # C2's west face (x = -2)
        c.rect(-2.0, y - 0.2, -1.7, y + 0.2)
    for y in (15.5, 24.0, -8.5, -21.0):   # C2's east face (x = +2)
        c.rect(1.7, y - 0.2, 2.0, y + 0.2)

    # Furniture and pillars (centre x, centre y, width, height).
    blocks = [
        # N3 west hall (x -14..-2.2, y 22.1..31.7): four columns, a counter.
        (-10.5, 25.0, 0.4, 0.4), (-5.5, 25.0, 0.4, 0.4),
        (-10.5, 29.0, 0.4, 0.4), (-5.5, 29.0, 0.4, 0.4),
        (-8.0, 31.2, 3.0, 0.6),
        # N3 middle hall (x -26..-14.2): two tables.
        (-22.0, 26.5, 2.4, 1.2), (-17.5, 28.5, 1.6, 1.6),
        # Hall B (x 2.2..12, y 22.1..31.7), on the route: two columns west
        # of the route, a table and a cabinet in its north-west part.
        (5.0, 25.0, 0.4, 0.4), (5.0, 29.0, 0.4, 0.4),
        (8.5, 30.0, 2.0, 0.8), (2.6, 31.2, 0.6, 0.8),
        # Room C (x 12.2..20, y 22.1..31.7): a cabinet, a table, north part.
        (17.0, 31.3, 2.0, 0.6), (15.5, 29.3, 1.6, 0.8),
        # N3 east room (x 20.2..31.7): desks.
        (26.0, 28.0, 1.6, 0.8), (29.5, 24.5, 0.8, 1.6),
        # N1 east lab (x 6.2..16, y 1.7..9.9): a bench.
        (11.0, 5.8, 3.0, 0.8),
        # Room A, N1 west (x -21..-13.2), on the route: a desk and a cabinet
        # against the walls, the way from door -15 to door -17 kept clear.
        (-20.0, 8.8, 1.4, 0.8), (-13.5, 7.5, 0.4, 1.6),
        # N1 far west room: shelves.
        (-30.0, 5.5, 0.6, 3.0), (-25.0, 8.5, 2.0, 0.6),
        # N2 rooms: tables.
        (-13.0, 18.0, 1.6, 0.8), (-27.5, 17.5, 1.2, 1.2), (21.0, 18.0, 2.4, 1.0),
        # S1 west room (x -16..-6.2): a pillar and a table.
        (-11.0, -6.0, 0.4, 0.4), (-13.0, -4.0, 1.6, 0.8),
        # S2 west room (x -31.7..-20.2): two blocks.
        (-27.0, -18.0, 2.0, 1.0), (-23.0, -19.5, 0.6, 0.6),
        # S3 east hall (x 2.2..14, y -31.7..-22.1): six columns.
        (5.0, -25.0, 0.4, 0.4), (8.0, -25.0, 0.4, 0.4), (11.0, -25.0, 0.4, 0.4),
        (5.0, -29.0, 0.4, 0.4), (8.0, -29.0, 0.4, 0.4), (11.0, -29.0, 0.4, 0.4),
        # S3 west rooms: a table, a cabinet.
        (-13.0, -27.0, 2.4, 1.2), (-31.2, -24.5, 0.6, 2.0),
        # S2 east: a table.
        (26.5, -18.0, 1.6, 1.6),
    ]
    for b in blocks:
        block(c, *b)
    return c


INI = """\
// A campus building floor, 64 m x 64 m centred on the W origin (x, y in
// -32..32; 1280 x 1280 px of 0.05 m): a 3 m corridor C1 along x (y -1.5..1.5)
// and a 4 m corridor C2 along y (x -2..2) crossing at the origin, a 3 m
// corridor C3 north (y 10.1..13.1) and a 3.6 m corridor C6 south
// (y -13.7..-10.1), a 2 m passage (x 8.2..10.2, y 13.3..21.9) from C3 into
// hall B (x 2.2..12, y 22.1..31.7), six rows of rooms of 4 m x 4 m to
// 12 m x 9.6 m, every door 2 m wide, pillars and furniture in the large
// rooms, doors or pilasters every few metres along the corridors.
// Walls 0.2 m (outer 0.3 m). Both files are written by
//   python3 scripts/make_campus_map.py
// (standard library only; deterministic): edit the layout there, not here.
[world]
type               = image
file               = campus.pgm
resolution_m       = %(res)g   // m per pixel
origin_x_m         = %(ox)g    // m, W x of the image's bottom-left corner
origin_y_m         = %(oy)g    // m, W y of the image's bottom-left corner
occupied_threshold = 0.5    // dark pixels (grey < 128) are walls
wall_height_m      = 0.5    // m
border_walls       = true
"""


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    parser = argparse.ArgumentParser(
        description="Write worlds/campus.pgm and worlds/campus.ini (the "
        "64 m x 64 m campus floor) into OUT_DIR.")
    parser.add_argument("out_dir", nargs="?",
                        default=os.path.join(here, "..", "worlds"),
                        help="where to write them (default: worlds/)")
    out = parser.parse_args().out_dir
    path = os.path.join(out, "campus.pgm")
    campus().write_pgm(path)
    print("wrote", os.path.normpath(path))
    ini = os.path.join(out, "campus.ini")
    with open(ini, "w") as f:
        f.write(INI % {"res": RES, "ox": X0, "oy": Y0})
    print("wrote", os.path.normpath(ini))


if __name__ == "__main__":
    main()
