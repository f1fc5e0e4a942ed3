"""Writes the add-on, with its built native module, as a zip to install from
Blender's preferences (Add-ons > Install...):  addon_zip.py OUT.zip"""
import pathlib
import sys
import zipfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "addon" / "popup_book"


def main(out):
    if not list(PACKAGE.glob("_popup_native*.so")):
        sys.exit("addon-zip: the native module is not built; run make build first")
    files = sorted(p for p in PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    pathlib.Path(out).parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for path in files:
            z.write(path, path.relative_to(PACKAGE.parent))
    print("addon-zip: wrote %s (%d files); install it from Blender's Preferences > Add-ons > Install" % (out, len(files)))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "build/popup_book.zip")
