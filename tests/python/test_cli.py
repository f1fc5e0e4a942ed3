"""The command line: usage, simulate, check, and refusal of bad design files."""
import copy
import json
import re

import numpy as np
import pytest

from conftest import (COUPLER_CROSSING, EXAMPLE_IDS, EXAMPLES, FIGURE9, PM_ROOT, UNDER_PAGE, load, poses,
                      run_cli, shoelace, world_vertices)


def simulated(cli_simulated, name):
    """The file written by `simulate` for an example, after asserting it succeeded."""
    out, proc = cli_simulated[name]
    assert proc.returncode == 0, proc.stderr
    return out


# --- help and usage errors ---------------------------------------------------

@pytest.mark.parametrize("flag", ["--help", "-h", "help"])
def test_tool_help(cli, flag):
    proc = run_cli(cli, flag)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: popup-book <command>")
    assert "simulate DESIGN.json" in proc.stdout and "check DESIGN.json" in proc.stdout


@pytest.mark.parametrize("command, options", [
    ("simulate", ["-o OUT.json", "--samples N", "--max-step MM"]),
    ("check", ["--ground-collision on|off", "--max-step MM"]),
])
def test_command_help(cli, command, options):
    for flag in ("--help", "-h"):
        proc = run_cli(cli, command, flag)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.startswith(f"usage: popup-book {command} DESIGN.json")
        for option in options:
            assert option in proc.stdout


EX = str(PM_ROOT)

USAGE_ERRORS = {
    "no command": ([], "no command given"),
    "unknown command": (["frobnicate"], "unknown command 'frobnicate'"),
    "simulate unknown option": (["simulate", EX, "-o", "{out}", "--fast"], "unknown option '--fast'"),
    "check unknown option": (["check", EX, "--samples", "100"], "unknown option '--samples'"),
    "-o without value": (["simulate", EX, "-o"], "option '-o' needs a value"),
    "--samples without value": (["simulate", EX, "-o", "{out}", "--samples"], "option '--samples' needs a value"),
    "check --max-step without value": (["check", EX, "--max-step"], "option '--max-step' needs a value"),
    "--ground-collision without value": (["check", EX, "--ground-collision"],
                                         "option '--ground-collision' needs a value"),
    "--samples 10": (["simulate", EX, "-o", "{out}", "--samples", "10"],
                     "--samples takes a whole number from 64 to 100000, not '10'"),
    "--samples 63": (["simulate", EX, "-o", "{out}", "--samples", "63"], "--samples takes a whole number"),
    "--samples abc": (["simulate", EX, "-o", "{out}", "--samples", "abc"], "not 'abc'"),
    "--samples 64.5": (["simulate", EX, "-o", "{out}", "--samples", "64.5"], "not '64.5'"),
    "--max-step 0": (["simulate", EX, "-o", "{out}", "--max-step", "0"], "--max-step takes a positive number, not '0'"),
    "--max-step -1": (["simulate", EX, "-o", "{out}", "--max-step", "-1"], "--max-step takes a positive number"),
    "--max-step abc": (["simulate", EX, "-o", "{out}", "--max-step", "abc"], "not 'abc'"),
    "--max-step nan": (["simulate", EX, "-o", "{out}", "--max-step", "nan"], "not 'nan'"),
    "--max-step 1mm": (["simulate", EX, "-o", "{out}", "--max-step", "1mm"], "not '1mm'"),
    "check --max-step 0": (["check", EX, "--max-step", "0"], "--max-step takes a positive number, not '0'"),
    "--ground-collision yes": (["check", EX, "--ground-collision", "yes"],
                               "--ground-collision takes on or off, not 'yes'"),
    "simulate without -o": (["simulate", EX], "simulate needs -o OUT.json"),
    "simulate two files": (["simulate", EX, EX, "-o", "{out}"], "simulate takes one design file"),
    "check without file": (["check"], "check takes one design file"),
}


@pytest.mark.parametrize("args, message", USAGE_ERRORS.values(), ids=USAGE_ERRORS.keys())
def test_usage_errors_exit_2(cli, tmp_path, args, message):
    out = tmp_path / "out.json"
    proc = run_cli(cli, *[a.replace("{out}", str(out)) for a in args])
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert proc.stderr.startswith("popup-book: ")
    assert message in proc.stderr
    assert "usage: popup-book" in proc.stderr  # the usage follows the message
    assert not out.exists()  # nothing written on a usage error


# --- simulate ---------------------------------------------------------------

@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_simulate_writes_a_design_file(cli_simulated, name):
    out, proc = cli_simulated[name]
    assert proc.returncode == 0, proc.stderr
    d = load(out)
    assert (d["format"], d["version"], d["units"]) == ("popup-book/design", 1, "mm")
    # the linkage tree is kept as given
    given = load(EXAMPLES[EXAMPLE_IDS.index(name)])["linkage_tree"]["nodes"]
    assert [n["parameters"] for n in d["linkage_tree"]["nodes"]] == [n["parameters"] for n in given]

    patches, hinges = d["patches"], d["hinges"]
    assert patches and hinges
    assert [p["id"] for p in patches] == list(range(len(patches)))
    for p in patches:
        assert len(p["polygon"]) >= 3
        assert shoelace(p["polygon"]) > 1e-6, f"patch {p['id']} is not counter-clockwise"
    assert sum(p["role"] == "ground" for p in patches) == 1
    for h in hinges:
        i, j = h["patches"]
        assert i != j and 0 <= i < len(patches) and 0 <= j < len(patches)
        assert np.linalg.norm(np.subtract(h["line"][1], h["line"][0])) > 1e-6

    # the message tells what was written
    t = d["motion"]["t"]
    assert f"{len(patches)} patches, {len(hinges)} hinges, {len(t)} states" in proc.stdout

    # motion: >= 64 states, t increasing from exactly 0 to exactly 1
    assert len(t) >= 64
    assert t[0] == 0.0 and t[-1] == 1.0
    assert np.all(np.diff(t) > 0)
    assert len(d["motion"]["poses"]) == len(t)
    for state in d["motion"]["poses"]:
        assert len(state) == len(patches)
        assert all(len(pose) == 16 for pose in state)
    P = poses(d)
    np.testing.assert_allclose(P[0], np.broadcast_to(np.eye(4), P[0].shape), atol=1e-12)  # flat layout at t = 0


def test_simulate_samples_option(cli, tmp_path):
    out = tmp_path / "out.json"
    proc = run_cli(cli, "simulate", PM_ROOT, "-o", out, "--samples", "200")
    assert proc.returncode == 0, proc.stderr
    t = load(out)["motion"]["t"]
    assert len(t) >= 200 and np.all(np.diff(t) > 0)


def test_simulate_max_step_option(cli, tmp_path, cli_simulated):
    # a smaller step gives more states, and no vertex moves further than it
    out = tmp_path / "out.json"
    proc = run_cli(cli, "simulate", PM_ROOT, "-o", out, "--max-step", "0.25")
    assert proc.returncode == 0, proc.stderr
    fine = load(out)
    coarse = load(simulated(cli_simulated, "pm_root"))
    assert len(fine["motion"]["t"]) > len(coarse["motion"]["t"])
    step = max(np.linalg.norm(np.diff(v, axis=0), axis=-1).max() for v in world_vertices(fine))
    assert step <= 0.25 + 1e-9


# --- check --------------------------------------------------------------------

def assert_check_passes(cli, path):
    proc = run_cli(cli, "check", path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "degrees of freedom: 1 " in proc.stdout
    assert "FAIL" not in proc.stdout
    assert proc.stdout.rstrip().endswith("all checks passed")
    return proc


@pytest.mark.parametrize("name", EXAMPLE_IDS)
def test_check_passes_on_examples_and_simulated_output(cli, cli_simulated, name):
    assert_check_passes(cli, EXAMPLES[EXAMPLE_IDS.index(name)])
    assert_check_passes(cli, simulated(cli_simulated, name))


def test_check_reports_figure9_parameter_count(cli):
    # the paper's Figure 9 example: 9 nodes, 98 parameters
    proc = assert_check_passes(cli, FIGURE9)
    assert "9 linkage tree nodes (4 mechanisms, 5 extended patches), 98 parameters" in proc.stdout


def test_check_finds_coupler_crossing(cli):
    proc = run_cli(cli, "check", COUPLER_CROSSING)
    assert proc.returncode == 1
    assert "some checks FAILED" in proc.stdout
    assert re.search(r"collisions \(\d+ states, page is an obstacle\): 2 pairs\s+FAIL", proc.stdout)
    # root rocker T4 against the child's coupler, and the child's T4 against the pull-tab's T4
    assert re.search(r"patch 3 \(T4 of node 0\) passes through patch 6 \(T3 of node 1\)",
                     proc.stdout)
    assert re.search(r"patch 7 \(T4 of node 1\) passes through patch 11 \(pull-tab T4\)", proc.stdout)
    assert "degrees of freedom: 1 " in proc.stdout  # only the collision fails


def test_check_finds_patches_under_the_page(cli, tmp_path):
    # the design's options make the page an obstacle
    proc = run_cli(cli, "check", UNDER_PAGE)
    assert proc.returncode == 1
    assert "page is an obstacle" in proc.stdout
    for patch in (5, 6, 7):
        assert re.search(rf"patch {patch} \(T\d of node 1\) passes through the page for t in", proc.stdout)
    assert "passes through patch" not in proc.stdout  # nothing else collides
    assert "some checks FAILED" in proc.stdout

    # the page is no obstacle: it passes
    proc = run_cli(cli, "check", UNDER_PAGE, "--ground-collision", "off")
    assert proc.returncode == 0, proc.stdout
    assert "page not an obstacle" in proc.stdout and "all checks passed" in proc.stdout

    # the design's option off: passes, unless --ground-collision on says otherwise
    design = load(UNDER_PAGE)
    design["options"]["ground_collision"] = False
    path = tmp_path / "under_page_off.json"
    path.write_text(json.dumps(design))
    assert run_cli(cli, "check", path).returncode == 0
    proc = run_cli(cli, "check", path, "--ground-collision", "on")
    assert proc.returncode == 1 and "passes through the page" in proc.stdout


# --- bad design files -------------------------------------------------------

def _set(design, path, value):
    """design[path[0]][path[1]]... = value on a copy."""
    d = copy.deepcopy(design)
    target = d
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return d


def _move_vertex(d):
    d = copy.deepcopy(d)
    d["patches"][2]["polygon"][1][0] += 1.0  # 1 mm
    return d


def _shear_pose(d):
    d = copy.deepcopy(d)
    d["motion"]["poses"][40][2][1] += 0.1  # rotation block no longer orthonormal
    return d


def _few_samples(d):
    d = copy.deepcopy(d)
    m = d["motion"]
    m["t"], m["poses"] = m["t"][:31] + [1.0], m["poses"][:31] + [m["poses"][-1]]  # 32 states
    return d


def _drop_tree(d):
    d = copy.deepcopy(d)
    del d["linkage_tree"]
    return d


def _short_parameters(d):
    d = copy.deepcopy(d)
    d["linkage_tree"]["nodes"][0]["parameters"].pop()  # a PM has 12
    return d


def _child_parameters(d):
    d = copy.deepcopy(d)
    d["linkage_tree"]["nodes"][1]["parameters"] += [0, 0]  # a hinged child PM has 10
    return d


# name: (base design: "given" linkage tree only or "simulated", change, message fragments)
BAD_FILES = {
    "wrong format": ("given", lambda d: _set(d, ["format"], "something/else"), ["format", "popup-book/design"]),
    "version 2": ("given", lambda d: _set(d, ["version"], 2), ["version", "2"]),
    "units": ("given", lambda d: _set(d, ["units"], "in"), ["units", "mm"]),
    "missing linkage_tree": ("given", _drop_tree, ["missing", "linkage_tree"]),
    "PM with 11 parameters": ("given", _short_parameters, ["node 0", "PM", "12 parameters", "11"]),
    "child PM with 12 parameters": ("child", _child_parameters, ["node 1", "PM", "10 parameters", "12"]),
    "parameter not a number": ("given", lambda d: _set(d, ["linkage_tree", "nodes", 0, "parameters", 3], "80"),
                               ["linkage_tree.nodes[0].parameters[3]", "number"]),
    "vertex moved 1 mm": ("simulated", _move_vertex, ["patches[2].polygon"]),
    "hinge moved 1 mm": ("simulated", lambda d: _set(d, ["hinges", 1, "line", 0, 1], d["hinges"][1]["line"][0][1] + 1),
                         ["hinges[1].line"]),
    "pose not rigid": ("simulated", _shear_pose, ["motion.poses[40][2]", "rigid"]),
    "fewer than 64 samples": ("simulated", _few_samples, ["motion.t", "64", "32"]),
}


@pytest.fixture(scope="module")
def bases(cli_simulated):
    return {"given": load(PM_ROOT), "child": load(UNDER_PAGE),
            "simulated": load(simulated(cli_simulated, "pm_root"))}


@pytest.mark.parametrize("base, change, fragments", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_bad_design_files_are_refused(cli, tmp_path, bases, base, change, fragments):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(change(bases[base])))
    commands = [["check", path]]
    if base != "simulated":  # derived data (geometry, motion) is simulate's to rebuild: see below
        commands.append(["simulate", path, "-o", tmp_path / "out.json"])
    for args in commands:
        proc = run_cli(cli, *args)
        assert proc.returncode == 1, (proc.stdout, proc.stderr)
        # "popup-book: FILE: where: what"
        assert proc.stderr.startswith(f"popup-book: {path}: "), proc.stderr
        for fragment in fragments:
            assert fragment in proc.stderr
    assert not (tmp_path / "out.json").exists()


def test_missing_file_is_refused(cli, tmp_path):
    path = tmp_path / "nothere.json"
    proc = run_cli(cli, "check", path)
    assert proc.returncode == 1
    assert proc.stderr.startswith("popup-book: ") and str(path) in proc.stderr
    assert "No such file or directory" in proc.stderr


def test_not_json_is_refused(cli, tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "popup-book/design", ')
    proc = run_cli(cli, "check", path)
    assert proc.returncode == 1
    assert proc.stderr.startswith(f"popup-book: {path}: not valid JSON")
    assert "line 1" in proc.stderr  # where


def test_simulate_rebuilds_stale_geometry(cli, tmp_path, bases):
    # The linkage tree is the source of truth, and the refusal of a moved
    # vertex says "run popup-book simulate": simulate must then rebuild it.
    path = tmp_path / "stale.json"
    path.write_text(json.dumps(_move_vertex(bases["simulated"])))
    out = tmp_path / "out.json"
    proc = run_cli(cli, "simulate", path, "-o", out)
    assert proc.returncode == 0, proc.stderr
    assert load(out)["patches"] == bases["simulated"]["patches"]
