#!/usr/bin/env python3
"""Writes pictures decoded, for popup-gpu-bench on a machine without image
codecs: one BGRA matrix per picture name in an OpenCV FileStorage file
(YAML, gzipped when the name ends in .gz).

usage: decode_pictures.py OUT.yml.gz PICTURE.png [PICTURE.png ...]
"""
import gzip
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "python"))
from seen_from_above import read_png_rgba  # noqa: E402


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out_path = sys.argv[1]
    with (gzip.open if out_path.endswith(".gz") else open)(out_path, "wt") as out:
        out.write("%YAML:1.0\n---\n")
        for picture in map(pathlib.Path, sys.argv[2:]):
            bgra = read_png_rgba(picture)[:, :, [2, 1, 0, 3]]
            height, width, _ = bgra.shape
            out.write(f"{picture.stem}: !!opencv-matrix\n   rows: {height}\n   cols: {width}\n   dt: \"4u\"\n   data: [ ")
            out.write(", ".join(map(str, bgra.reshape(-1).tolist())))
            out.write(" ]\n")


if __name__ == "__main__":
    main()
