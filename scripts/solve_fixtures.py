#!/usr/bin/env python3
"""The stored solved designs the blueprint tests read
(tests/fixtures/designs/solved_*.json): each bench pair solved by
`popup-book solve` with its defaults and seed 1, stored without what a
design's reader derives again (patches, hinges, slits, motion, energy,
fidelity, the search's alternatives and statistics). Run from anywhere:

usage: solve_fixtures.py POPUP_BOOK_BINARY [--pairs car:robot,egg:chick]
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "tests" / "fixtures" / "designs"
PAIRS = ["car:robot", "balloon:rocket", "egg:chick", "caterpillar:butterfly", "disk:triangle", "square:disk",
         "square:triangle", "heart:rose"]
# What the design's reader needs; the rest it derives from these.
KEPT = ["format", "version", "units", "page", "patterns", "linkage_tree", "options", "outlines", "refinement"]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("binary")
    parser.add_argument("--pairs", default=",".join(PAIRS))
    args = parser.parse_args()
    binary = str(pathlib.Path(args.binary).resolve())
    for pair in args.pairs.split(","):
        source, target = pair.split(":")
        with tempfile.TemporaryDirectory() as scratch:
            solved = pathlib.Path(scratch) / "design.json"
            # Run from the repository root: the design names its pictures relative to it.
            done = subprocess.run([binary, "solve", f"blend_samples/pictures/{source}.png",
                                   f"blend_samples/pictures/{target}.png", "-o", str(solved), "--seed", "1"],
                                  cwd=ROOT, capture_output=True, text=True)
            if done.returncode != 0:
                sys.exit(f"{pair}: solve failed: {done.stderr.strip()}")
            design = json.loads(solved.read_text())
        stored = {key: design[key] for key in KEPT if key in design}
        out = FIXTURES / f"solved_{source}_{target}.json"
        out.write_text(json.dumps(stored, indent=1, sort_keys=True) + "\n")
        print(f"wrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
