#!/usr/bin/python3
"""Make the input pictures for the solver's benchmark and samples.

Writes 512x512 RGBA PNGs (transparent background) into
blend_samples/pictures/:

* disk.png, triangle.png, square.png: the paper's simple shapes, drawn here
  with an analytic signed distance (antialiased edge), a solid fill colour,
  a soft diagonal gradient and soft stripes (so that texture painting and
  face flips can be checked: the pattern is not mirror-symmetric).
* car, robot, egg, chick, caterpillar, butterfly, balloon, rocket, penguin,
  bear, heart, rose: OpenMoji
  colour SVGs (CC BY-SA 4.0), rasterised from the copies committed in
  blend_samples/pictures/openmoji/ (see the README there for the source).

Requirements (Debian 12):
  * /usr/bin/python3 with numpy (python3-numpy); no PIL, no OpenCV: PNGs are
    read and written here with zlib + struct.
  * rsvg-convert, from the Debian package librsvg2-bin
    (`apt-get install -y librsvg2-bin`), for the OpenMoji pictures only.
    Measured with rsvg-convert 2.54.7 (Debian 12); another librsvg version
    may give slightly different antialiased edge pixels.

Usage:
  /usr/bin/python3 scripts/make_pictures.py            # write all pictures
  /usr/bin/python3 scripts/make_pictures.py --check    # also print checks
  /usr/bin/python3 scripts/make_pictures.py --sheet /tmp/sheet.png
  /usr/bin/python3 scripts/make_pictures.py --import-svgs /tmp/om/package
      (copy the used colour SVGs from an unpacked `npm pack openmoji` into
       blend_samples/pictures/openmoji/; only needed to refresh them)

Output is deterministic: the PNG encoder below has fixed filter choice and
zlib level, no timestamps or other metadata chunks.
"""

import argparse
import os
import shutil
import struct
import subprocess
import sys
import zlib
from collections import deque

import numpy as np

SIZE = 512
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT_DIR = os.path.join(ROOT, "blend_samples", "pictures")
SVG_DIR = os.path.join(OUT_DIR, "openmoji")

# name -> (codepoint, OpenMoji annotation)
OPENMOJI = {
    "car": ("1F697", "automobile"),
    "robot": ("1F916", "robot"),
    "egg": ("1F95A", "egg"),
    "chick": ("1F424", "baby chick"),
    "caterpillar": ("1F41B", "bug"),
    "butterfly": ("1F98B", "butterfly"),
    "balloon": ("1F388", "balloon"),
    "rocket": ("1F680", "rocket"),
    "penguin": ("1F427", "penguin"),
    "bear": ("1F43B", "bear"),
    "heart": ("2764", "red heart"),
    "rose": ("1F339", "rose"),
}
SHAPES = ("disk", "triangle", "square")


# ---------------------------------------------------------------- PNG I/O

def _chunk(tag, data):
    return (struct.pack(">I", len(data)) + tag + data
            + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))


def write_png(path, rgba):
    """Write an HxWx4 uint8 array as an 8-bit RGBA PNG, deterministically.

    Each row gets the PNG filter (None, Sub, Up, Average, Paeth) with the
    smallest sum of absolute signed residuals (the libpng heuristic)."""
    rgba = np.ascontiguousarray(rgba, dtype=np.uint8)
    h, w, c = rgba.shape
    assert c == 4
    x = rgba.reshape(h, w * 4).astype(np.int16)
    a = np.zeros_like(x)            # left neighbour (same channel)
    a[:, 4:] = x[:, :-4]
    b = np.zeros_like(x)            # above
    b[1:] = x[:-1]
    cc = np.zeros_like(x)           # above-left
    cc[1:, 4:] = x[:-1, :-4]
    p = a + b - cc
    pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - cc)
    paeth = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, cc))
    cands = [x, x - a, x - b, x - ((a + b) >> 1), x - paeth]
    cands = [(f & 0xFF).astype(np.uint8) for f in cands]
    cost = np.stack([np.abs(f.view(np.int8).astype(np.int32)).sum(axis=1)
                     for f in cands])
    best = np.argmin(cost, axis=0)
    raw = bytearray()
    for y in range(h):
        raw.append(int(best[y]))
        raw += cands[best[y]][y].tobytes()
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)
    data = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr)
            + _chunk(b"IDAT", zlib.compress(bytes(raw), 9))
            + _chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(data)


def read_png(data):
    """Decode an 8-bit, non-interlaced RGB or RGBA PNG to HxWx4 uint8."""
    if isinstance(data, str):
        with open(data, "rb") as f:
            data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, hdr = 8, [], None
    while pos < len(data):
        n, tag = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if tag == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat.append(body)
        elif tag == b"IEND":
            break
    w, h, depth, ctype, _, _, interlace = hdr
    if depth != 8 or ctype not in (2, 6) or interlace:
        raise ValueError("unsupported PNG (depth %d, type %d, interlace %d)"
                         % (depth, ctype, interlace))
    bpp = 4 if ctype == 6 else 3
    stride = w * bpp
    raw = zlib.decompress(b"".join(idat))
    out = bytearray(h * stride)
    prev = bytearray(stride)
    for y in range(h):
        ft = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if ft == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 0xFF
        elif ft == 2:
            line = bytearray((np.frombuffer(line, np.uint8)
                              + np.frombuffer(prev, np.uint8)).tobytes())
        elif ft == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 0xFF
        elif ft == 4:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                up = prev[i]
                ul = prev[i - bpp] if i >= bpp else 0
                pp = left + up - ul
                pa, pb, pc = abs(pp - left), abs(pp - up), abs(pp - ul)
                pr = left if (pa <= pb and pa <= pc) else (up if pb <= pc else ul)
                line[i] = (line[i] + pr) & 0xFF
        elif ft != 0:
            raise ValueError("bad PNG filter %d" % ft)
        out[y * stride:(y + 1) * stride] = line
        prev = line
    img = np.frombuffer(bytes(out), np.uint8).reshape(h, w, bpp)
    if bpp == 3:
        img = np.concatenate([img, np.full((h, w, 1), 255, np.uint8)], axis=2)
    return img.copy()


# ---------------------------------------------------------- simple shapes

def _grid():
    c = (np.arange(SIZE, dtype=np.float64) + 0.5)   # pixel centres
    return np.meshgrid(c, c)                         # x right, y down


def _polygon_sdf(x, y, verts):
    """Signed distance (pixels, negative inside) to a convex polygon; the
    vertices may wind either way (the inside test uses their own winding)."""
    v = np.asarray(verts, dtype=np.float64)
    n = len(v)
    dist = np.full(x.shape, np.inf)
    inside = np.ones(x.shape, dtype=bool)
    area2 = sum(v[i, 0] * v[(i + 1) % n, 1] - v[(i + 1) % n, 0] * v[i, 1]
                for i in range(n))
    s = 1.0 if area2 > 0 else -1.0
    for i in range(n):
        (x0, y0), (x1, y1) = v[i], v[(i + 1) % n]
        ex, ey = x1 - x0, y1 - y0
        t = np.clip(((x - x0) * ex + (y - y0) * ey) / (ex * ex + ey * ey), 0, 1)
        dist = np.minimum(dist, np.hypot(x - x0 - t * ex, y - y0 - t * ey))
        inside &= s * (ex * (y - y0) - ey * (x - x0)) >= 0
    return np.where(inside, -dist, dist)


def _shape_sdf(name, x, y):
    cx = cy = SIZE / 2.0
    if name == "disk":                       # diameter 80% of the side
        return np.hypot(x - cx, y - cy) - 0.40 * SIZE
    if name == "square":                     # side 385 px (75.2%): the edges
        h = 192.5                            # fall mid-pixel, antialiased
        return _polygon_sdf(x, y, [(cx - h, cy - h), (cx + h, cy - h),
                                   (cx + h, cy + h), (cx - h, cy + h)])
    if name == "triangle":                   # upright equilateral, side 86%
        side = 0.86 * SIZE
        hh = side * np.sqrt(3.0) / 2.0       # height; bounding box centred
        return _polygon_sdf(x, y, [(cx, cy - hh / 2), (cx + side / 2, cy + hh / 2),
                                   (cx - side / 2, cy + hh / 2)])
    raise KeyError(name)


# fill colour, stripe colour, stripe direction (degrees from +x), period (px)
_SHAPE_STYLE = {
    "disk": ((226, 82, 62), (255, 196, 120), 30.0, 40.0),
    "triangle": ((52, 110, 214), (150, 220, 255), 120.0, 36.0),
    "square": ((60, 160, 80), (230, 240, 120), 60.0, 44.0),
}


def draw_shape(name):
    x, y = _grid()
    sd = _shape_sdf(name, x, y)
    alpha = np.clip(0.5 - sd, 0.0, 1.0)      # one-pixel antialiased edge
    fill, stripe, ang, period = _SHAPE_STYLE[name]
    fill = np.array(fill, np.float64) / 255.0
    stripe = np.array(stripe, np.float64) / 255.0
    # soft gradient: lighter at the top left, darker at the bottom right
    g = ((x + y) / (2.0 * SIZE)) - 0.5                # -0.5 .. 0.5
    shade = 1.0 - 0.45 * g
    # soft stripes (smooth, so the PNG stays small and nothing aliases)
    th = np.deg2rad(ang)
    u = (x * np.cos(th) + y * np.sin(th)) / period
    s = 0.5 + 0.5 * np.cos(2.0 * np.pi * u)
    s = s * s * (3.0 - 2.0 * s)                       # smoothstep: crisper
    mix = 0.35 * s[..., None]
    rgb = (fill * (1.0 - mix) + stripe * mix) * shade[..., None]
    rgb = np.clip(rgb, 0.0, 1.0)
    img = np.zeros((SIZE, SIZE, 4), np.uint8)
    img[..., :3] = np.round(rgb * 255.0).astype(np.uint8)
    img[..., 3] = np.round(alpha * 255.0).astype(np.uint8)
    img[img[..., 3] == 0, :3] = 0
    return img


# ------------------------------------------------------------- OpenMoji

def rasterise_svg(svg_path):
    exe = shutil.which("rsvg-convert")
    if exe is None:
        sys.exit("make_pictures: rsvg-convert not found; "
                 "apt-get install -y librsvg2-bin")
    png = subprocess.run([exe, "--width", str(SIZE), "--height", str(SIZE),
                          "--format", "png", svg_path],
                         check=True, stdout=subprocess.PIPE).stdout
    img = read_png(png)
    assert img.shape == (SIZE, SIZE, 4), img.shape
    img[img[..., 3] == 0, :3] = 0
    return img


def import_svgs(package_dir):
    os.makedirs(SVG_DIR, exist_ok=True)
    for name, (code, _) in sorted(OPENMOJI.items()):
        src = os.path.join(package_dir, "color", "svg", code + ".svg")
        shutil.copyfile(src, os.path.join(SVG_DIR, code + ".svg"))
        print("copied", src)


# --------------------------------------------------------------- checks

def _components(mask):
    """4-connected components of a boolean mask: (labels, sizes)."""
    h, w = mask.shape
    flat = mask.ravel()
    lab = np.zeros(h * w, np.int32)
    sizes = []
    for start in np.flatnonzero(flat):
        if lab[start]:
            continue
        k = len(sizes) + 1
        lab[start] = k
        q, n = deque([start]), 0
        while q:
            i = q.popleft()
            n += 1
            r, c = divmod(i, w)
            for j, ok in ((i - w, r > 0), (i + w, r < h - 1),
                          (i - 1, c > 0), (i + 1, c < w - 1)):
                if ok and flat[j] and not lab[j]:
                    lab[j] = k
                    q.append(j)
        sizes.append(n)
    return lab.reshape(h, w), sizes


def check(name, img):
    a = img[..., 3]
    border = np.concatenate([a[0], a[-1], a[:, 0], a[:, -1]])
    fg = a >= 128
    _, parts = _components(fg)
    _, parts_any = _components(a > 0)
    bg_lab, bg_sizes = _components(~fg)
    edge = set(np.unique(np.concatenate([bg_lab[0], bg_lab[-1],
                                         bg_lab[:, 0], bg_lab[:, -1]])))
    holes = [s for k, s in enumerate(bg_sizes, 1) if k not in edge]
    ys, xs = np.nonzero(a)
    parts = sorted(parts, reverse=True)
    info = {
        "size": "%dx%d" % (img.shape[1], img.shape[0]),
        "transparent_px": float((a == 0).mean()),
        "border_alpha_max": int(border.max()),
        "partial_alpha_px": int(((a > 0) & (a < 255)).sum()),
        "bbox": (int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())),
        "parts": parts,
        "parts_any_alpha": sorted(parts_any, reverse=True),
        "holes": sorted(holes, reverse=True),
    }
    print("%-12s %s transparent %.3f border-alpha %d edge-px %d bbox %s "
          "parts(alpha>=128) %d %s parts(alpha>0) %d holes %d %s"
          % (name, info["size"], info["transparent_px"],
             info["border_alpha_max"], info["partial_alpha_px"], info["bbox"],
             len(parts), parts[:6], len(parts_any), len(holes),
             info["holes"][:6]))
    return info


def contact_sheet(path, images, cols=4):
    """Each picture over a checkerboard, its alpha mask beneath it."""
    cell = SIZE // 2
    rows = (len(images) + cols - 1) // cols
    sheet = np.full((rows * 2 * cell, cols * cell, 3), 255, np.uint8)
    yy, xx = np.mgrid[0:cell, 0:cell]
    checker = np.where(((yy // 16) + (xx // 16)) % 2, 200, 240)[..., None]
    for k, (name, img) in enumerate(images):
        small = img.reshape(cell, 2, cell, 2, 4).astype(np.float64).mean(axis=(1, 3))
        al = small[..., 3:4] / 255.0
        comp = small[..., :3] * al + checker * (1.0 - al)
        r, c = divmod(k, cols)
        y0, x0 = r * 2 * cell, c * cell
        sheet[y0:y0 + cell, x0:x0 + cell] = np.round(comp).astype(np.uint8)
        m = np.where(small[..., 3] > 0, 255 - np.round(small[..., 3]), 255)
        m[small[..., 3] == 0] = 255
        mask = np.repeat(m[..., None], 3, axis=2).astype(np.uint8)
        mask[small[..., 3] == 0] = (255, 235, 235)     # exactly transparent
        sheet[y0 + cell:y0 + 2 * cell, x0:x0 + cell] = mask
        sheet[y0:y0 + 2 * cell, x0] = 0
        sheet[y0, x0:x0 + cell] = 0
    rgba = np.concatenate([sheet, np.full(sheet.shape[:2] + (1,), 255, np.uint8)], 2)
    write_png(path, rgba)
    print("wrote", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=OUT_DIR, help="output folder")
    ap.add_argument("--check", action="store_true", help="print checks")
    ap.add_argument("--sheet", help="also write a contact sheet PNG here")
    ap.add_argument("--import-svgs", metavar="PKG",
                    help="copy the used SVGs from an unpacked openmoji package")
    args = ap.parse_args()
    if args.import_svgs:
        import_svgs(args.import_svgs)
    os.makedirs(args.out, exist_ok=True)
    images = []
    for name in SHAPES:
        images.append((name, draw_shape(name)))
    for name, (code, _) in OPENMOJI.items():
        images.append((name, rasterise_svg(os.path.join(SVG_DIR, code + ".svg"))))
    for name, img in images:
        write_png(os.path.join(args.out, name + ".png"), img)
        if args.check:
            back = read_png(os.path.join(args.out, name + ".png"))
            assert np.array_equal(back, img), name
            check(name, img)
    if args.sheet:
        contact_sheet(args.sheet, images)


if __name__ == "__main__":
    main()
