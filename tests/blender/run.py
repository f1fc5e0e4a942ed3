"""Runs the add-on's tests inside Blender:

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/run.py [-- PYTEST ARGS]

The add-on is enabled from this checkout through a temporary scripts folder."""
import os
import sys
import tempfile

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def use_checkout_addon(scripts):
    addons = os.path.join(scripts, "addons")
    os.makedirs(addons)
    os.symlink(os.path.join(ROOT, "addon", "popup_book"), os.path.join(addons, "popup_book"))
    bpy.context.preferences.filepaths.script_directory = scripts
    bpy.utils.refresh_script_paths()


def main():
    import pytest

    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    with tempfile.TemporaryDirectory(prefix="popup-blender-tests-") as scripts:
        use_checkout_addon(scripts)
        return pytest.main([HERE, "-p", "no:cacheprovider", "-q", *args])


if __name__ == "__main__":
    sys.exit(main())
