#!/usr/bin/env python3
"""Tiny PNG reader (zlib only) and the image checks of the render tests.

usage:
  pngstats.py info A.png                       size, distinct colours, luminance spread, water pixels
  pngstats.py not_blank A.png                  terrain colours vary across the image
  pngstats.py water A.png [X Y R] [--min N]    water-blue pixels (in the box of half-size R around X,Y)
  pngstats.py differ A.png B.png X Y R         A and B differ around (X,Y) and A has water there
  pngstats.py mean A.png X Y R                 the mean colour in the box of half-size R around X,Y
  pngstats.py share A.png R G B TOL            the share of pixels within TOL (per channel) of R,G,B
  pngstats.py crop_share A.png W H R G B TOL   the same in the top-left W x H (a window on a larger screen)
  pngstats.py edges_bg A.png W H R G B TOL     the same on the left and right columns of that W x H,
                                               rows 15 %..85 % (the Hud's lines are above and below)
  pngstats.py where A.png X0 Y0 X1 Y1 R G B TOL  the pixels within TOL of R,G,B in the box X0..X1, Y0..Y1
                                               (inclusive, origin top left): count, mean x, mean y,
                                               min x, max x (0 0 0 0 0 when none)
A pixel is "water" when blue clearly dominates (b > r + 50 and b > g + 25): the terrain ramp,
the background and the Hud hold no such colour (shaders/terrain.frag).
"""
import collections
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise SystemExit("%s: not a PNG" % path)
    pos, idat, w = 8, b"", None
    palette = None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", body)
            if depth != 8 or interlace != 0 or ctype not in (0, 2, 3, 4, 6):
                raise SystemExit("%s: unsupported PNG (depth %d, colour type %d)" % (path, depth, ctype))
        elif kind == b"PLTE":
            palette = [tuple(body[i:i + 3]) for i in range(0, len(body), 3)]
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    bpp = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(idat)
    stride = w * bpp
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + ((a + b) >> 1)) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else (b if pb <= pc else c))) & 255
        rows.append(line)
        prev = line
    px = []
    for line in rows:
        if ctype == 2:
            px.append([tuple(line[i:i + 3]) for i in range(0, stride, 3)])
        elif ctype == 6:
            px.append([tuple(line[i:i + 3]) for i in range(0, stride, 4)])
        elif ctype == 3:
            px.append([palette[v] for v in line])
        elif ctype == 0:
            px.append([(v, v, v) for v in line])
        else:
            px.append([(line[i],) * 3 for i in range(0, stride, 2)])
    return w, h, px


def is_water(p):
    r, g, b = p
    return b > r + 50 and b > g + 25


def box(w, h, x, y, r):
    return max(0, x - r), max(0, y - r), min(w, x + r + 1), min(h, y + r + 1)


def water_count(img, x=None, y=None, r=None):
    w, h, px = img
    x0, y0, x1, y1 = (0, 0, w, h) if x is None else box(w, h, x, y, r)
    return sum(1 for yy in range(y0, y1) for xx in range(x0, x1) if is_water(px[yy][xx]))


def lum(p):
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]


def main(argv):
    cmd = argv[1]
    if cmd == "info":
        img = read_png(argv[2])
        w, h, px = img
        cols = set(p for row in px for p in row)
        ls = [lum(p) for row in px for p in row]
        m = sum(ls) / len(ls)
        sd = (sum((v - m) ** 2 for v in ls) / len(ls)) ** 0.5
        print("size %dx%d distinct_colours %d luminance_sd %.1f water_pixels %d" % (w, h, len(cols), sd, water_count(img)))
        return 0
    if cmd == "not_blank":
        w, h, px = read_png(argv[2])
        # The middle of the image (away from the Hud): many colours, a luminance spread, and
        # terrain rather than background in most of it.
        region = [px[y][x] for y in range(h // 4, 3 * h // 4) for x in range(w // 4, 3 * w // 4)]
        cols = len(set(region))
        ls = [lum(p) for p in region]
        m = sum(ls) / len(ls)
        sd = (sum((v - m) ** 2 for v in ls) / len(ls)) ** 0.5
        bg, bg_n = collections.Counter(region).most_common(1)[0]
        share_bg = bg_n / len(region)
        print("central region: %d distinct colours, luminance sd %.1f, most common colour %s on %.0f%%"
              % (cols, sd, bg, 100 * share_bg))
        ok = cols > 2000 and sd > 8.0 and share_bg < 0.2
        print("not blank" if ok else "FAIL: the image looks blank or flat")
        return 0 if ok else 1
    if cmd == "water":
        img = read_png(argv[2])
        rest = argv[3:]
        want = 1
        if "--min" in rest:
            want = int(rest[rest.index("--min") + 1])
            rest = rest[:rest.index("--min")]
        n = water_count(img, *map(int, rest)) if rest else water_count(img)
        print("water pixels: %d (want >= %d)" % (n, want))
        return 0 if n >= want else 1
    if cmd == "differ":
        a, b = read_png(argv[2]), read_png(argv[3])
        x, y, r = map(int, argv[4:7])
        w, h, pa = a
        _, _, pb = b
        x0, y0, x1, y1 = box(w, h, x, y, r)
        near = [(pa[yy][xx], pb[yy][xx]) for yy in range(y0, y1) for xx in range(x0, x1)]
        diff_near = sum(1 for p, q in near if sum(abs(i - j) for i, j in zip(p, q)) > 30)
        wa, wb = water_count(a, x, y, r), water_count(b, x, y, r)
        # Far from the source (outside a box three times as wide, and away from the Hud's text
        # at the top and bottom) the two images are the same terrain.
        far_total = far_diff = 0
        for yy in range(90, h - 40, 3):
            for xx in range(0, w, 3):
                if abs(xx - x) <= 3 * r and abs(yy - y) <= 3 * r:
                    continue
                far_total += 1
                if sum(abs(i - j) for i, j in zip(pa[yy][xx], pb[yy][xx])) > 30:
                    far_diff += 1
        print("around (%d,%d) +-%d: %d pixels differ, water %d with vs %d without; far away %d of %d differ"
              % (x, y, r, diff_near, wa, wb, far_diff, far_total))
        ok = diff_near >= 50 and wa >= 50 and wb == 0 and far_diff <= 0.01 * far_total
        print("differ where the source is" if ok else "FAIL")
        return 0 if ok else 1
    if cmd == "mean":
        w, h, px = read_png(argv[2])
        x, y, r = map(int, argv[3:6])
        x0, y0, x1, y1 = box(w, h, x, y, r)
        ps = [px[yy][xx] for yy in range(y0, y1) for xx in range(x0, x1)]
        print("%.1f %.1f %.1f" % tuple(sum(p[i] for p in ps) / len(ps) for i in range(3)))
        return 0
    if cmd == "share":
        w, h, px = read_png(argv[2])
        c = tuple(map(int, argv[3:6]))
        tol = int(argv[6])
        n = sum(1 for row in px for p in row if all(abs(p[i] - c[i]) <= tol for i in range(3)))
        print("%.4f" % (n / float(w * h)))
        return 0
    if cmd == "where":
        w, h, px = read_png(argv[2])
        x0, y0, x1, y1 = map(int, argv[3:7])
        c = tuple(map(int, argv[7:10]))
        tol = int(argv[10])
        hits = [(x, y) for y in range(max(0, y0), min(h - 1, y1) + 1) for x in range(max(0, x0), min(w - 1, x1) + 1)
                if all(abs(px[y][x][i] - c[i]) <= tol for i in range(3))]
        if not hits:
            print("0 0 0 0 0")
        else:
            print("%d %.2f %.2f %d %d" % (len(hits), sum(p[0] for p in hits) / len(hits),
                                          sum(p[1] for p in hits) / len(hits), min(p[0] for p in hits),
                                          max(p[0] for p in hits)))
        return 0
    if cmd in ("crop_share", "edges_bg"):
        w, h, px = read_png(argv[2])
        cw, ch = min(w, int(argv[3])), min(h, int(argv[4]))
        c = tuple(map(int, argv[5:8]))
        tol = int(argv[8])
        if cmd == "crop_share":
            ps = [px[y][x] for y in range(ch) for x in range(cw)]
        else:
            ps = [px[y][x] for y in range(int(0.15 * ch), int(0.85 * ch)) for x in (0, 1, cw - 2, cw - 1)]
        n = sum(1 for p in ps if all(abs(p[i] - c[i]) <= tol for i in range(3)))
        print("%.4f" % (n / float(len(ps))))
        return 0
    raise SystemExit("unknown command " + cmd)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
