"""Regenerates blend_samples/<source>_to_<target>/ for every sample pair:
the two input pictures, popup.blend, design.json (with its motion and
textures), preview.mp4 and the blueprint (PDF, SVG), through the headless
add-on (addon/popup_cli.py).  Run by `make samples`."""
import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
PICTURES = ROOT / "blend_samples" / "pictures"
# The paper's three simple pairs, then textured picture pairs.
PAIRS = [("disk", "triangle"), ("square", "disk"), ("square", "triangle"),
         ("car", "robot"), ("egg", "chick"), ("caterpillar", "butterfly")]
OPTIONS = ["--ground-collision", "--seed", "1", "--frames", "36", "--resolution", "320x240", "--samples", "8",
           "--dpi", "60"]


def main():
    failed = []
    for source, target in PAIRS:
        out = ROOT / "blend_samples" / ("%s_to_%s" % (source, target))
        if out.exists():
            shutil.rmtree(out)
        inputs = out / "inputs"
        inputs.mkdir(parents=True)
        for name in (source, target):
            shutil.copy(PICTURES / (name + ".png"), inputs / (name + ".png"))
        print("samples: %s -> %s" % (source, target), flush=True)
        # Blender keeps $HOME in every saved file (the file browser's default
        # folder); shared samples must not carry the home of whoever made them.
        done = subprocess.run([str(ROOT / "scripts" / "popup-headless.sh"), str(inputs / (source + ".png")),
                               str(inputs / (target + ".png")), "--out", str(out), *OPTIONS],
                              env=dict(os.environ, HOME="/"))
        if done.returncode != 0:
            failed.append(out.name)
    if failed:
        sys.exit("samples: failed: %s" % ", ".join(failed))
    print("samples: written in blend_samples/<source>_to_<target>/")


if __name__ == "__main__":
    main()
