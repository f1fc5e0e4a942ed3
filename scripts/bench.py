#!/usr/bin/env python3
"""The solver benchmark: each case with each preset, a table on the terminal
and JSON in a file.

usage: bench.py POPUP_BOOK_BINARY OUT_DIR [--paper-limit S] [--cases a,b] [--presets fast,paper]
"""
import argparse
import json
import pathlib
import re
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
PICTURES = ROOT / "blend_samples" / "pictures"
CASES = [
    ("disk-triangle", "disk", "triangle", "simple"),
    ("square-disk", "square", "disk", "simple"),
    ("square-triangle", "square", "triangle", "simple"),
    ("car-robot", "car", "robot", "picture"),
    ("egg-chick", "egg", "chick", "picture"),
    ("caterpillar-butterfly", "caterpillar", "butterfly", "picture"),
]
TARGET_SECONDS = {"simple": 10.0, "picture": 60.0}


def counts(tree):
    c = {"PM": 0, "VM": 0, "SM": 0, "EP": 0}
    for node in tree["nodes"]:
        c[node["type"]] += 1
    return c


def run_case(binary, out_dir, name, source, target, preset, paper_limit):
    out = out_dir / f"{name}.{preset}.json"
    out.unlink(missing_ok=True)
    cmd = [binary, "solve", str(PICTURES / f"{source}.png"), str(PICTURES / f"{target}.png"), "-o", str(out),
           "--preset", preset, "--seed", "1"]
    if preset == "paper":
        cmd += ["--time-limit", str(paper_limit)]
    start = time.monotonic()
    solved = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.monotonic() - start
    row = {"case": name, "preset": preset, "wall_s": wall, "exit": solved.returncode}
    if not out.exists():
        row["error"] = (solved.stderr.strip().splitlines() or ["no output"])[-1]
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
    head = f"{'case':<22} {'preset':<6} {'wall s':>7} {'evals':>7} {'ev/s':>6} {'E':>7} {'Ec':>7} {'Ea':>7} {'Ef':>7} " \
           f"{'PM':>2} {'VM':>2} {'SM':>2} {'EP':>2} {'free':>4} {'check':>5}  note"
    lines = [head, "-" * len(head)]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['case']:<22} {r['preset']:<6} {r['wall_s']:7.1f}  error: {r['error']}")
            continue
        m = r["mechanisms"]
        notes = []
        if r["time_capped"]:
            notes.append("time-capped")
        kind = next(k for n, _, _, k in CASES if n == r["case"])
        if r["preset"] == "fast" and r["wall_s"] > TARGET_SECONDS[kind]:
            notes.append(f"over the {TARGET_SECONDS[kind]:.0f} s target")
        lines.append(
            f"{r['case']:<22} {r['preset']:<6} {r['wall_s']:7.1f} {r['evaluations']:7d} {r['evaluations_per_s']:6.0f} "
            f"{r['E']:7.4f} {r['Ec']:7.4f} {r['Ea']:7.4f} {r['Ef']:7.4f} {m['PM']:2d} {m['VM']:2d} {m['SM']:2d} {m['EP']:2d} "
            f"{'yes' if r['collision_free'] else 'no':>4} {r['check']:>5}  {', '.join(notes)}")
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
    # Energy of fast against paper on each case.
    for name, *_ in CASES:
        pair = {r["preset"]: r for r in rows if r["case"] == name and "E" in r}
        if "fast" in pair and "paper" in pair:
            pair["fast"]["no_worse_than_paper"] = pair["fast"]["E"] <= pair["paper"]["E"] + 1e-9
    print()
    print(table(rows))
    print()
    print(blueprint_table(rows))
    worse = [r["case"] for r in rows if r.get("no_worse_than_paper") is False]
    if worse:
        print("fast is worse than paper on:", ", ".join(worse))
    (out_dir / "bench.json").write_text(json.dumps(rows, indent=1))
    print(f"\nbench: designs and bench.json in {out_dir}/ (paper preset capped at {args.paper_limit:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
