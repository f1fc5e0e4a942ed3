#!/usr/bin/env python3
"""The solver benchmark: each case with each preset, a table on the terminal
and JSON in a file.

usage: bench.py POPUP_BOOK_BINARY OUT_DIR [--paper-limit S] [--cases a,b] [--presets fast,paper]
"""
import argparse
import json
import pathlib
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
    ("balloon-rocket", "balloon", "rocket", "picture"),
    ("penguin-bear", "penguin", "bear", "picture"),
    ("heart-rose", "heart", "rose", "picture"),
]
TARGET_SECONDS = {"simple": 10.0, "picture": 20.0}
# What a reader must see (issue 11): every flat state's IoU at least this
# (heart to rose, as extreme a pair as any, at least 0.70), and 0.90 on
# average over every state of every case.
TARGET_IOU = 0.85
TARGET_IOU_EXTREME = {"heart-rose": 0.70}
TARGET_MEAN_IOU = 0.90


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
        "iou": design["fidelity"]["iou"],
        "redundant_share": design["fidelity"]["redundant_share"],
        "unrepresented_share": design["fidelity"]["unrepresented_share"],
    })
    return row


def table(rows):
    head = f"{'case':<22} {'preset':<6} {'wall s':>7} {'evals':>7} {'ev/s':>6} {'E':>7} {'Ec':>7} {'Ea':>7} {'Ef':>7} " \
           f"{'PM':>2} {'VM':>2} {'SM':>2} {'EP':>2} {'free':>4} {'check':>5} {'IoU 1':>5} {'IoU 2':>5} " \
           f"{'red 1':>5} {'red 2':>5}  note"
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
        floor = TARGET_IOU_EXTREME.get(r["case"], TARGET_IOU)
        if r["preset"] == "fast" and min(r["iou"]) < floor:
            notes.append(f"IoU under {floor:.2f}")
        lines.append(
            f"{r['case']:<22} {r['preset']:<6} {r['wall_s']:7.1f} {r['evaluations']:7d} {r['evaluations_per_s']:6.0f} "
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
    worse = [r["case"] for r in rows if r.get("no_worse_than_paper") is False]
    if worse:
        print("fast shows the pictures less well than paper on:", ", ".join(worse))
    fast = [r for r in rows if r["preset"] == "fast" and "iou" in r]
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
