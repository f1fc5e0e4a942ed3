"""Shared fixtures: the built native module and command line, and the
example designs."""
import json
import os
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("POPUP_BUILD", ROOT / "build"))
sys.path.insert(0, str(ROOT / "addon" / "popup_book"))

EXAMPLES = sorted((ROOT / "blend_samples" / "designs").glob("*.json"))
BROKEN = ROOT / "tests" / "fixtures" / "designs"


@pytest.fixture(scope="session")
def native():
    import _popup_native
    return _popup_native


@pytest.fixture(scope="session")
def cli():
    binary = BUILD / "popup-book"
    assert binary.exists(), f"build the project first: {binary} is missing"
    return str(binary)


def load(path):
    return json.loads(pathlib.Path(path).read_text())


# --- helpers shared by the test modules -------------------------------------

import struct
import subprocess
import zlib

import numpy as np

EXAMPLE_IDS = [p.stem for p in EXAMPLES]
PM_ROOT = ROOT / "blend_samples" / "designs" / "pm_root.json"
FIGURE9 = ROOT / "blend_samples" / "designs" / "figure9.json"
COUPLER_CROSSING = BROKEN / "coupler_crossing.json"
UNDER_PAGE = BROKEN / "under_page.json"


def run_cli(cli, *args):
    """Runs popup-book with `args`; returns the CompletedProcess (text)."""
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, timeout=120)


def shoelace(polygon):
    """Signed area of a 2D polygon [[x, y], ...]: positive when counter-clockwise."""
    p = np.asarray(polygon, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def poses(design):
    """motion.poses as an array [state, patch, 4, 4]."""
    return np.asarray(design["motion"]["poses"], dtype=float).reshape(len(design["motion"]["t"]), -1, 4, 4)


def world_vertices(design, pose_array=None):
    """Patch vertices over the motion: a list (per patch) of arrays [state, vertex, 3]."""
    P = poses(design) if pose_array is None else pose_array
    out = []
    for i, patch in enumerate(design["patches"]):
        flat = np.array([[x, y, 0.0, 1.0] for x, y in patch["polygon"]])  # flat layout, z = 0
        out.append(np.einsum("sij,vj->svi", P[:, i], flat)[..., :3])
    return out


def write_png_rgba(path, rgba):
    """Writes an 8-bit RGBA image (array [h, w, 4], uint8) as a minimal PNG."""
    rgba = np.ascontiguousarray(rgba, dtype=np.uint8)
    h, w, _ = rgba.shape

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    raw = b"".join(b"\x00" + rgba[row].tobytes() for row in range(h))  # filter 0 per row
    png = (b"\x89PNG\r\n\x1a\n"
           + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))  # 8 bit, colour type 6 (RGBA)
           + chunk(b"IDAT", zlib.compress(raw))
           + chunk(b"IEND", b""))
    pathlib.Path(path).write_bytes(png)


@pytest.fixture(scope="session")
def cli_simulated(cli, tmp_path_factory):
    """Every example simulated once by `popup-book simulate` with default
    options: {name: (path of the written file, CompletedProcess)}."""
    out_dir = tmp_path_factory.mktemp("simulated")
    result = {}
    for example in EXAMPLES:
        out = out_dir / example.name
        result[example.stem] = (out, run_cli(cli, "simulate", example, "-o", out))
    return result
