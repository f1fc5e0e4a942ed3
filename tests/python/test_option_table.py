"""The option table through the binding: `solve`'s keyword defaults and the
command line's --help and flag checks come from it."""
import subprocess

import pytest


def test_solve_keyword_defaults_are_the_table(native):
    table = {o["name"]: o for o in native.option_table()}
    # pybind11 writes the defaults into the signature line of the docstring.
    signature = native.solve.__doc__.splitlines()[0]
    for name in ("max_mechanisms", "max_extended", "alternatives", "threads", "seed"):
        assert "%s: int = %d" % (name, table[name]["default"]) in signature, name
    assert "ground_collision: bool = %s" % table["ground_collision"]["default"] in signature
    assert "preset: str = '%s'" % table["preset"]["default"] in signature


def test_cli_help_lists_every_solve_option_with_its_default(native, cli):
    shown = subprocess.run([cli, "solve", "--help"], capture_output=True, text=True, check=True).stdout
    for option in native.option_table():
        if option["command"] != "solve" or option["name"] == "page_height":
            continue
        flag = option["flag"] if option["type"] != "bool" or not option["default"] else "--no-" + option["flag"][2:]
        assert flag in shown, flag
        if option["type"] in ("int", "float") and option["name"] != "page_width":
            assert "default %g" % option["default"] in shown, option["name"]


@pytest.mark.parametrize("name", ["max_mechanisms", "max_extended", "threads", "alternatives"])
def test_cli_refuses_just_beyond_the_tables_range(native, cli, tmp_path, name):
    option = {o["name"]: o for o in native.option_table()}[name]
    done = subprocess.run([cli, "solve", "a.png", "b.png", "-o", str(tmp_path / "x.json"), option["flag"],
                           str(option["max"] + 1)], capture_output=True, text=True)
    assert done.returncode == 2
    assert "%s takes a whole number from %d to %d" % (option["flag"], option["min"], option["max"]) in done.stderr
