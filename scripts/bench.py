#!/usr/bin/env python3
"""The solver benchmark: each case with each preset, a table on the terminal
and JSON in a file.

usage: bench.py POPUP_BOOK_BINARY OUT_DIR [--paper-limit S] [--cases a,b] [--presets fast,paper]
"""
import argparse
import json
import os
import pathlib
import re
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PICTURES = ROOT / "blend_samples" / "pictures"
CASES = [
    ("disk-triangle", "disk", "triangle", "simple"),
    ("square-disk", "square", "disk", "simple"),
    ("square-triangle", "square", "triangle", "simple"),
    ("car-robot", "car", "robot", "picture"),
    ("egg-chick", "egg", "chick", "picture"),
    ("caterpillar-butterfly", "caterpillar", "butterfly", "picture"),
    ("balloon-rocket", "balloon", "rocket", "picture"),
    ("penguin-bear", "penguin", "bear", "picture"),
    ("heart-rose", "heart", "rose", "picture"),
    # A picture of 12000 x 12000 pixels (car.png enlarged): memory and time
    # before the search (decoding, analysis, the page) with the search cut at 10 s.
    ("car12000-robot", "car@12000", "robot", "large"),
]
TARGET_SECONDS = {"simple": 10.0, "picture": 20.0, "large": 30.0}
# What a reader must see (issue 11): every flat state's IoU at least this
# (heart to rose, as extreme a pair as any, at least 0.70), and 0.90 on
# average over every state of every picture and simple case.
TARGET_IOU = 0.85
TARGET_IOU_EXTREME = {"heart-rose": 0.70}
TARGET_MEAN_IOU = 0.90
LARGE_TIME_LIMIT = 10


def picture(name, out_dir):
    """A benchmark picture; NAME@SIDE is NAME enlarged to SIDE pixels a side
    (nearest neighbour), made once into OUT_DIR."""
    if "@" not in name:
        return PICTURES / f"{name}.png"
    base, side = name.split("@")
    path = out_dir / f"{base}_{side}.png"
    if not path.exists():
        sys.path.insert(0, str(ROOT / "scripts"))
        from make_pictures import read_png
        small = read_png(str(PICTURES / f"{base}.png"))
        side = int(side)
        rows = np.arange(side) * small.shape[0] // side
        cols = np.arange(side) * small.shape[1] // side
        pack = zlib.compressobj(1)
        data = bytearray()
        for r in rows:  # row by row: the whole picture would take gigabytes
            data += pack.compress(b"\0" + small[r, cols].tobytes())
        data += pack.flush()
        chunk = lambda tag, body: struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body))
        path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", side, side, 8, 6, 0, 0, 0)) +
                         chunk(b"IDAT", bytes(data)) + chunk(b"IEND", b""))
    return path


def run_measured(cmd):
    """Runs `cmd`; returns its exit code, stderr and peak resident memory (MB)."""
    with tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)  # the child's own rusage, not all children's
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        return proc.returncode, err.read(), usage.ru_maxrss / 1024.0


def counts(tree):
    c = {"PM": 0, "VM": 0, "SM": 0, "EP": 0}
    for node in tree["nodes"]:
        c[node["type"]] += 1
    return c


def run_case(binary, out_dir, name, source, target, preset, paper_limit):
    out = out_dir / f"{name}.{preset}.json"
    out.unlink(missing_ok=True)
    cmd = [binary, "solve", str(picture(source, out_dir)), str(picture(target, out_dir)), "-o", str(out),
           "--preset", preset, "--seed", "1"]
    if name.startswith("car12000"):
        cmd += ["--time-limit", str(LARGE_TIME_LIMIT)]
    elif preset == "paper":
        cmd += ["--time-limit", str(paper_limit)]
    start = time.monotonic()
    code, stderr, peak_mb = run_measured(cmd)
    wall = time.monotonic() - start
    row = {"case": name, "preset": preset, "wall_s": wall, "peak_mb": peak_mb, "exit": code}
    if not out.exists():
        row["error"] = (stderr.strip().splitlines() or ["no output"])[-1]
        return row
    design = json.loads(out.read_text())
    check = subprocess.run([binary, "check", str(out)], capture_output=True, text=True)
    stats, energy = design["solve"], design["energy"]
    row.update({
        "evaluations": stats["evaluations"],
        "evaluations_per_s": stats["evaluations_per_second"],
        "time_capped": stats["timed_out"],
        "E": energy["E"], "Ec": energy["Ec"], "Ea": energy["Ea"], "Ef": energy["Ef"],
        "collision_free": energy["collision_free"],
        "mechanisms": counts(design["linkage_tree"]),
        "configuration": stats["configuration"],
        "check": "pass" if check.returncode == 0 else "FAIL",
        "iou": design["fidelity"]["iou"],
        "redundant_share": design["fidelity"]["redundant_share"],
        "unrepresented_share": design["fidelity"]["unrepresented_share"],
    })
    add_blueprint(binary, row, out)
    return row


def add_blueprint(binary, row, design):
    """Lays the design out on A4 (`popup-book blueprint`): its sheets and how
    full they are (the pieces' paper over the sheets' printable area)."""
    out = design.with_suffix(".pdf")
    laid = subprocess.run([binary, "blueprint", str(design), "-o", str(out)], capture_output=True, text=True)
    found = re.search(r"on (\d+) \w+ sheets.*?, (\d+)% of the sheets", laid.stdout)
    if laid.returncode != 0 or not found:
        row["blueprint_error"] = (laid.stderr.strip().splitlines() or ["no output"])[-1]
        return
    row["sheets"], row["fill"] = int(found.group(1)), int(found.group(2)) / 100.0
    row["craft_warnings"] = sum(1 for line in laid.stderr.splitlines() if line.startswith("warning:"))


def blueprint_table(rows):
    head = f"{'case':<22} {'preset':<6} {'sheets':>6} {'fill':>5} {'warnings':>8}"
    lines = [head, "-" * len(head)]
    for r in rows:
        if "sheets" in r:
            lines.append(f"{r['case']:<22} {r['preset']:<6} {r['sheets']:6d} {100 * r['fill']:4.0f}% {r['craft_warnings']:8d}")
        elif "blueprint_error" in r:
            lines.append(f"{r['case']:<22} {r['preset']:<6}  blueprint error: {r['blueprint_error']}")
    return "\n".join(lines)


def table(rows):
    head = f"{'case':<22} {'preset':<6} {'wall s':>7} {'peak MB':>7} {'evals':>7} {'ev/s':>6} {'E':>7} {'Ec':>7} {'Ea':>7} {'Ef':>7} " \
           f"{'PM':>2} {'VM':>2} {'SM':>2} {'EP':>2} {'free':>4} {'check':>5} {'IoU 1':>5} {'IoU 2':>5} " \
           f"{'red 1':>5} {'red 2':>5}  note"
    lines = [head, "-" * len(head)]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['case']:<22} {r['preset']:<6} {r['wall_s']:7.1f} {r['peak_mb']:7.0f}  error: {r['error']}")
            continue
        m = r["mechanisms"]
        notes = []
        if r["time_capped"]:
            notes.append("time-capped")
        kind = next(k for n, _, _, k in CASES if n == r["case"])
        if r["preset"] == "fast" and r["wall_s"] > TARGET_SECONDS[kind]:
            notes.append(f"over the {TARGET_SECONDS[kind]:.0f} s target")
        floor = TARGET_IOU_EXTREME.get(r["case"], TARGET_IOU)
        if r["preset"] == "fast" and kind != "large" and min(r["iou"]) < floor:
            notes.append(f"IoU under {floor:.2f}")
        lines.append(
            f"{r['case']:<22} {r['preset']:<6} {r['wall_s']:7.1f} {r['peak_mb']:7.0f} {r['evaluations']:7d} {r['evaluations_per_s']:6.0f} "
            f"{r['E']:7.4f} {r['Ec']:7.4f} {r['Ea']:7.4f} {r['Ef']:7.4f} {m['PM']:2d} {m['VM']:2d} {m['SM']:2d} {m['EP']:2d} "
            f"{'yes' if r['collision_free'] else 'no':>4} {r['check']:>5} {r['iou'][0]:5.3f} {r['iou'][1]:5.3f} "
            f"{r['redundant_share'][0]:5.2f} {r['redundant_share'][1]:5.2f}  {', '.join(notes)}")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("binary")
    parser.add_argument("out_dir")
    parser.add_argument("--paper-limit", type=float, default=60.0)
    parser.add_argument("--cases", default="")
    parser.add_argument("--presets", default="fast,paper")
    args = parser.parse_args()
    out_dir = pathlib.Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    wanted = set(filter(None, args.cases.split(",")))
    rows = []
    for name, source, target, _ in CASES:
        if wanted and name not in wanted:
            continue
        for preset in args.presets.split(","):
            rows.append(run_case(args.binary, out_dir, name, source, target, preset, args.paper_limit))
            print(table(rows[-1:]).splitlines()[-1], flush=True)
    # What a reader sees, fast against paper on each case: the two presets
    # rank by different objectives (fast by the refined silhouette, paper by
    # the published energy), so the common measure is the fidelity.
    for name, *_ in CASES:
        pair = {r["preset"]: r for r in rows if r["case"] == name and "iou" in r}
        if "fast" in pair and "paper" in pair:
            pair["fast"]["no_worse_than_paper"] = sum(pair["fast"]["iou"]) >= sum(pair["paper"]["iou"]) - 1e-9
    print()
    print(table(rows))
    print()
    print(blueprint_table(rows))
    worse = [r["case"] for r in rows if r.get("no_worse_than_paper") is False]
    if worse:
        print("fast shows the pictures less well than paper on:", ", ".join(worse))
    kinds = {n: k for n, _, _, k in CASES}
    fast = [r for r in rows if r["preset"] == "fast" and "iou" in r and kinds[r["case"]] != "large"]
    if fast:
        states = [v for r in fast for v in r["iou"]]
        mean = sum(states) / len(states)
        print(f"fast: mean IoU over {len(states)} states {mean:.3f} (target {TARGET_MEAN_IOU:.2f}), "
              f"lowest {min(states):.3f}")
    (out_dir / "bench.json").write_text(json.dumps(rows, indent=1))
    print(f"\nbench: designs and bench.json in {out_dir}/ (paper preset capped at {args.paper_limit:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
