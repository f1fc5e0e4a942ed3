"""The headless job (addon/popup_cli.py) loses nothing: --out holds one run's
complete set or the previous one untouched, whatever stops the run (Ctrl-C,
a kill, a late failure), and a second run into the same --out is refused
while one runs. Each test runs the job in a Blender of its own."""
import hashlib
import json
import os
import pathlib
import signal
import subprocess

import bpy
import pytest

CLI = pathlib.Path(__file__).resolve().parents[2] / "addon" / "popup_cli.py"
QUICK = ["--max-mechanisms", "1", "--max-extended", "0", "--seed", "3", "--resolution", "64x48", "--samples", "1",
         "--dpi", "40"]
SLOW_SOLVE = ["--preset", "paper", "--time-limit", "300"]  # runs until it is stopped


def start(pictures, out, *options):
    return subprocess.Popen([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                             str(CLI), "--", *map(str, pictures), "--out", str(out), *QUICK, *map(str, options)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for(job, text):
    """Reads the job's output until a line holds `text`."""
    for line in job.stdout:
        if text in line:
            return
    raise AssertionError("the job ended before printing %r: %s" % (text, job.stderr.read()))


def contents(folder):
    """Every file under `folder` (but the lock) and a digest of its bytes."""
    found = {}
    for here, _dirs, files in os.walk(folder):
        for name in files:
            path = pathlib.Path(here) / name
            if name != ".popup.lock":
                found[str(path.relative_to(folder))] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


@pytest.fixture(scope="module")
def finished(pictures, tmp_path_factory):
    """--out after one complete run, and what it holds."""
    out = tmp_path_factory.mktemp("out")
    job = start(pictures, out, "--frames", "3")
    _, err = job.communicate(timeout=600)
    assert job.returncode == 0, err
    held = contents(out)
    assert {"design.json", "popup.blend", "preview.mp4", "blueprint.pdf", "blueprint.svg"} <= set(held)
    assert any(name.startswith("design_textures/") for name in held)
    return out, held


@pytest.mark.parametrize("when, how", [("popup: solving", signal.SIGINT), ("popup: solving", signal.SIGTERM),
                                       ("popup: rendered frame 2", signal.SIGINT),
                                       ("popup: rendered frame 2", signal.SIGTERM)])
def test_an_interrupted_run_exits_non_zero_and_keeps_the_previous_set(finished, pictures, when, how):
    out, held = finished
    job = start(pictures, out, "--frames", "200", *(SLOW_SOLVE if "solving" in when else []))
    wait_for(job, when)
    job.send_signal(how)
    _, err = job.communicate(timeout=120)
    assert job.returncode == 128 + how  # not "done" and 0, as before
    assert "popup: interrupted (%s): nothing of this run was kept; '%s' holds the previous run's outputs as they " \
           "were" % (how.name, out) in err
    assert contents(out) == held  # byte for byte, no half-written video or blueprint
    assert sorted(os.listdir(out)) == sorted([".popup.lock", "design_textures", "design.json", "popup.blend",
                                              "preview.mp4", "blueprint.pdf", "blueprint.svg"])  # no staging left


def test_an_interrupt_of_a_first_run_leaves_no_outputs(pictures, tmp_path):
    job = start(pictures, tmp_path / "out", *SLOW_SOLVE)
    wait_for(job, "popup: solving")
    job.send_signal(signal.SIGINT)
    _, err = job.communicate(timeout=120)
    assert job.returncode == 130 and "'%s' holds no outputs" % (tmp_path / "out") in err
    assert os.listdir(tmp_path / "out") == [".popup.lock"]


def test_a_late_failure_keeps_the_previous_set(finished, pictures):
    out, held = finished
    job = start(pictures, out, "--frames", "3", "--resolution", "1x1")  # fails rendering, after the design
    _, err = job.communicate(timeout=600)
    assert job.returncode == 1
    assert "popup: error:" in err and "nothing of this run was kept" in err
    assert contents(out) == held


def test_a_second_run_into_the_same_folder_is_refused(finished, pictures):
    out, held = finished
    first = start(pictures, out, *SLOW_SOLVE)
    try:
        wait_for(first, "popup: solving")
        second = start(pictures, out, "--frames", "3")
        _, err = second.communicate(timeout=600)
        assert second.returncode == 1
        assert "another run (process %d) is writing into '%s'" % (first.pid, out) in err
    finally:
        first.send_signal(signal.SIGINT)
        first.communicate(timeout=120)
    assert contents(out) == held


@pytest.mark.parametrize("out, message", [("", "--out needs a folder name, not an empty one"),
                                          ("{file}", "is a file, not a folder")])
def test_bad_out_folders_are_refused_before_any_work(pictures, tmp_path, out, message):
    (tmp_path / "file").write_text("x")
    job = start(pictures, out.format(file=tmp_path / "file"), *SLOW_SOLVE)
    printed, err = job.communicate(timeout=120)
    assert job.returncode == 1 and message in err, err
    assert "popup: designing" not in printed  # refused before the solve began


def test_the_job_prints_the_ranking_and_builds_the_ranked_design_asked_for(finished, pictures, tmp_path):
    """Same seed, same ranking: --ranked 2 builds the plain run's second
    design, and its design.json lists the rest of the ranking, the best first."""
    best = json.loads((finished[0] / "design.json").read_text())
    job = start(pictures, tmp_path / "second", "--frames", "2", "--ranked", "2")
    printed, err = job.communicate(timeout=600)
    assert job.returncode == 0, err
    second = json.loads((tmp_path / "second" / "design.json").read_text())
    assert second["linkage_tree"] == best["alternatives"][0]["linkage_tree"]
    assert second["solve"]["configuration"] == best["alternatives"][0]["configuration"]
    assert [a["linkage_tree"] for a in second["alternatives"]] == (
        [best["linkage_tree"]] + [a["linkage_tree"] for a in best["alternatives"][1:]])
    assert "popup: ranked design 1: " in printed and "popup: ranked design 2 (built): " in printed


def test_a_ranked_design_past_the_ranking_is_refused_before_any_work(pictures, tmp_path):
    job = start(pictures, tmp_path / "out", "--ranked", "4")
    printed, err = job.communicate(timeout=120)
    assert job.returncode == 2 and "--ranked" in err and "must lie in 1..3" in err, err
    assert "popup: designing" not in printed
