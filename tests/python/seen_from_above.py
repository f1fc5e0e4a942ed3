"""What a reader sees of a design's flat states, computed here on a raster
with nothing from the solver: the picture straight from its PNG's alpha, the
paper as the design file's patch polygons moved by its own motion poses.

Used by the fidelity tests to check the solver's exact-polygon figures.
"""
import json
import pathlib
import struct
import zlib

import numpy as np


def read_png_alpha(path):
    """The alpha channel of an 8-bit RGBA, non-interlaced PNG, rows top first."""
    return read_png_rgba(path)[:, :, 3]


def read_png_rgba(path):
    """An 8-bit RGBA, non-interlaced PNG as a height x width x 4 array, rows top first."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour == 6 and interlace == 0, f"{path}: only 8-bit RGBA, non-interlaced"
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(height, 1 + 4 * width)
    rows = np.zeros((height, 4 * width), dtype=np.int32)
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        prior = rows[y - 1] if y else np.zeros_like(line)
        if kind == 0:
            rows[y] = line
        elif kind == 2:
            rows[y] = (line + prior) & 255
        else:  # sub, average and Paeth depend on the pixel to the left
            out = np.zeros_like(line)
            for x in range(line.size):
                left = out[x - 4] if x >= 4 else 0
                up, corner = prior[x], (prior[x - 4] if x >= 4 else 0)
                if kind == 1:
                    predictor = left
                elif kind == 3:
                    predictor = (left + up) // 2
                else:
                    p = left + up - corner
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                    predictor = left if pa <= pb and pa <= pc else (up if pb <= pc else corner)
                out[x] = (line[x] + predictor) & 255
            rows[y] = out
    return rows.reshape(height, width, 4).astype(np.uint8)


def inside_polygon(polygon, xs, ys):
    """Even-odd test of every grid point against one polygon."""
    inside = np.zeros(xs.shape, dtype=bool)
    n = len(polygon)
    for i in range(n):
        (x0, y0), (x1, y1) = polygon[i], polygon[(i + 1) % n]
        if y0 == y1:
            continue
        crosses = (ys >= min(y0, y1)) & (ys < max(y0, y1))
        x_at = x0 + (ys - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (xs < x_at)
    return inside


def seen_fidelity(design_path, mm_per_px=0.5, alpha_threshold=128):
    """Per flat state: IoU, redundant share and unrepresented share."""
    design_path = pathlib.Path(design_path)
    design = json.loads(design_path.read_text())
    roles = {p["id"]: p["role"] for p in design["patches"]}
    polygons = {p["id"]: p["polygon"] for p in design["patches"]}
    for o in design.get("outlines", []):
        polygons[o["patch"]] = o["polygon"]
    motion = design["motion"]
    assert motion["t"][0] == 0 and motion["t"][-1] == 1
    result = {"iou": [], "redundant_share": [], "unrepresented_share": []}
    for state, name, poses in ((0, "source", motion["poses"][0]), (1, "target", motion["poses"][-1])):
        ref = design["patterns"][name]
        path = pathlib.Path(ref["path"])
        if not path.exists():
            path = design_path.parent / path
        alpha = read_png_alpha(path)
        xmin, ymin, xmax, ymax = ref["bounds"]
        page_w, page_h = design["page"]["width"], design["page"]["height"]
        xs, ys = np.meshgrid(np.arange(-page_w / 2 + mm_per_px / 2, page_w / 2, mm_per_px),
                             np.arange(page_h / 2 - mm_per_px / 2, -page_h / 2, -mm_per_px))
        # The picture: its pixel under each grid point.
        col = np.floor((xs - xmin) / (xmax - xmin) * alpha.shape[1]).astype(int)
        row = np.floor((ymax - ys) / (ymax - ymin) * alpha.shape[0]).astype(int)
        on = (col >= 0) & (col < alpha.shape[1]) & (row >= 0) & (row < alpha.shape[0])
        picture = np.zeros(xs.shape, dtype=bool)
        picture[on] = alpha[row[on], col[on]] >= alpha_threshold
        paper = np.zeros(xs.shape, dtype=bool)
        for pid, polygon in polygons.items():
            if roles[pid] == "tab":
                continue
            m = np.array(poses[pid]).reshape(4, 4)
            posed = [tuple((m @ np.array([x, y, 0.0, 1.0]))[:2]) for x, y in polygon]
            paper |= inside_polygon(posed, xs, ys)
        both, either = np.sum(paper & picture), np.sum(paper | picture)
        result["iou"].append(both / either)
        result["redundant_share"].append(np.sum(paper & ~picture) / max(1, np.sum(paper)))
        result["unrepresented_share"].append(np.sum(picture & ~paper) / max(1, np.sum(picture)))
    return result


if __name__ == "__main__":
    import sys
    for arg in sys.argv[1:]:
        f = seen_fidelity(arg)
        print(arg, " ".join(f"{k} {v[0]:.3f}/{v[1]:.3f}" for k, v in f.items()))
