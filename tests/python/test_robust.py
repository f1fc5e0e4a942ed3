"""Nothing lost, nothing crashes: outputs written whole (an interrupted or
concurrent write leaves a complete file), output paths refused before any
work with the operating system's reason, hostile inputs refused with a
sentence naming their place."""
import json
import os
import signal
import struct
import subprocess
import time

import numpy as np
import pytest

from conftest import FIGURE9, PM_ROOT, ROOT, load, run_cli, write_png_rgba

CAR = ROOT / "blend_samples" / "pictures" / "car.png"
ROBOT = ROOT / "blend_samples" / "pictures" / "robot.png"


def partial_files(folder):
    return [name for name in os.listdir(folder) if name.endswith(".partial")]


def size_of(path):
    try:
        return os.path.getsize(path)
    except FileNotFoundError:  # renamed or removed meanwhile
        return 0


def freeze_mid_write(cli, args, folder):
    """Starts popup-book and stops it (SIGSTOP) while it writes its output: a
    partial file with bytes in it is there until the rename. Returns the
    stopped process, or None when the write finished before the stop came."""
    proc = subprocess.Popen([cli, *map(str, args)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    while proc.poll() is None:
        written = [name for name in partial_files(folder) if size_of(folder / name) > 0]
        if written:
            proc.send_signal(signal.SIGSTOP)
            if any(os.path.exists(folder / name) for name in written):
                return proc
            break
        time.sleep(0.0005)
    proc.kill()
    proc.wait()
    return None


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_write_leaves_the_previous_file(cli, tmp_path, how):
    out = tmp_path / "design.json"
    assert run_cli(cli, "simulate", PM_ROOT, "-o", out).returncode == 0
    previous = out.read_bytes()
    # A large file (figure 9 at 6000 states, some 40 MB) keeps the write going a while.
    for _attempt in range(20):
        proc = freeze_mid_write(cli, ["simulate", FIGURE9, "-o", out, "--samples", "6000"], tmp_path)
        if proc is not None:
            break
    assert proc is not None, "never caught the write in progress"
    proc.send_signal(how)
    if how != signal.SIGKILL:
        proc.send_signal(signal.SIGCONT)  # the handler runs once it goes on
    assert proc.wait(timeout=60) == -how  # ended by the signal, as without a handler
    assert out.read_bytes() == previous
    # Ctrl-C and kill remove the partial file; only SIGKILL, which nothing catches, leaves it.
    assert len(partial_files(tmp_path)) == (1 if how == signal.SIGKILL else 0)


def test_concurrent_writers_into_one_path_leave_one_complete_file(cli, tmp_path):
    out = tmp_path / "design.json"
    for _trial in range(6):
        runs = [subprocess.Popen([cli, "simulate", design, "-o", out, "--samples", "400"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                for design in (FIGURE9, PM_ROOT)]
        assert [run.wait(timeout=120) for run in runs] == [0, 0]
        written = load(out)  # complete JSON: one of the two designs, whole
        assert len(written["linkage_tree"]["nodes"]) in (9, 1)
        assert len(written["motion"]["t"]) >= 400
        assert run_cli(cli, "check", out, "--max-step", "5").returncode == 0
        assert not partial_files(tmp_path)


# --- output paths: checked first, one rule, the OS's reason -------------------

def commands(tmp_path, out):
    """Every command that writes, with inputs it would otherwise accept."""
    return {
        "solve": ["solve", CAR, ROBOT, "-o", out],
        "simulate": ["simulate", PM_ROOT, "-o", out],
        "paint": ["paint", PM_ROOT, "-o", out],
        "blueprint": ["blueprint", PM_ROOT, "-o", out],
    }


@pytest.mark.parametrize("command", ["solve", "simulate", "paint", "blueprint"])
def test_a_missing_folder_is_refused_by_every_command_before_any_work(cli, tmp_path, command):
    out = tmp_path / "no" / "such" / "out.json"
    args = commands(tmp_path, out)[command]
    if command == "solve":  # refused before the pictures are even read
        args[1], args[2] = tmp_path / "missing.png", tmp_path / "missing.png"
    done = run_cli(cli, *args)
    assert done.returncode == 1, done.stderr
    assert done.stderr == "popup-book: cannot write the %s '%s': the folder '%s' does not exist (create it first)\n" % (
        "PDF" if command == "blueprint" else "design file", out, out.parent)
    assert not (tmp_path / "no").exists()  # no command makes folders


@pytest.mark.parametrize("command", ["solve", "simulate", "paint", "blueprint"])
def test_unwritable_outputs_give_the_reason(cli, tmp_path, command):
    done = run_cli(cli, *commands(tmp_path, tmp_path)[command])
    assert done.returncode == 1 and "is a folder; give the" in done.stderr, done.stderr
    done = run_cli(cli, *commands(tmp_path, "/proc/x.json")[command])
    assert done.returncode == 1
    assert "cannot create a file in '/proc': No such file or directory" in done.stderr, done.stderr
    done = run_cli(cli, *commands(tmp_path, "")[command])
    assert done.returncode == 2 and "-o needs a file name, not an empty one" in done.stderr, done.stderr


def test_blueprint_refuses_a_bad_svg_path_before_writing_the_pdf(cli, tmp_path):
    pdf = tmp_path / "b.pdf"
    done = run_cli(cli, "blueprint", PM_ROOT, "-o", pdf, "--svg", tmp_path / "bad" / "x.svg")
    assert done.returncode == 1 and "cannot write the SVG" in done.stderr and "does not exist" in done.stderr
    assert not pdf.exists()
    done = run_cli(cli, "blueprint", PM_ROOT, "-o", pdf, "--svg", "")
    assert done.returncode == 2 and "--svg needs a file name" in done.stderr


# --- hostile inputs: sentences, not internals ------------------------------------

def write_design_text(tmp_path, text, name="hostile.json"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["check", "simulate", "paint", "blueprint"])
def test_deep_nesting_is_refused_by_every_command(cli, tmp_path, command):
    design = load(PM_ROOT)
    text = json.dumps(design).replace('"solve"', '"x"')
    deep = text[:-1] + ', "refinement": ' + "[" * 60000 + "]" * 60000 + "}"
    path = write_design_text(tmp_path, deep)
    out = tmp_path / ("o.pdf" if command == "blueprint" else "o.json")
    args = [command, path] + ([] if command == "check" else ["-o", out])
    done = run_cli(cli, *args)
    assert done.returncode == 1, done.stderr  # was a segmentation fault
    assert "arrays and objects nest deeper than 64 levels" in done.stderr and str(path) in done.stderr
    assert not out.exists()


def test_numbers_past_double_are_refused_without_echo(cli, tmp_path):
    text = PM_ROOT.read_text()
    path = write_design_text(tmp_path, text.replace('"width": 210', '"width": 1e400', 1))
    done = run_cli(cli, "check", path)
    assert done.returncode == 1
    assert "the number 1e400 is beyond what a double holds" in done.stderr and "line " in done.stderr
    path = write_design_text(tmp_path, text.replace('"width": 210', '"width": ' + "9" * 100000, 1))
    done = run_cli(cli, "check", path)
    assert done.returncode == 1 and "100000 characters long" in done.stderr and len(done.stderr) < 300


def test_a_huge_page_is_refused_before_any_work(cli, tmp_path):
    done = run_cli(cli, "solve", CAR, ROBOT, "-o", tmp_path / "x.json", "--page-size", "100000x100000",
                   "--time-limit", "5")
    # The option table's range, as a usage error (before the pictures are read).
    assert done.returncode == 2
    assert done.stderr.startswith("popup-book: --page-size takes a number from 50 to 1000 mm, not '100000'")


def test_pictures_too_large_to_decode_are_refused_with_their_size(cli, tmp_path):
    # Only headers: a PNG declaring 40000 x 40000 is refused before decoding;
    # a BMP of as many pixels trips OpenCV's limit of 2^30, which was an internal error.
    png = tmp_path / "huge.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + struct.pack(">I4sIIBBBBB", 13, b"IHDR", 40000, 40000, 8, 6, 0, 0, 0))
    done = run_cli(cli, "solve", png, ROBOT, "-o", tmp_path / "x.json")
    assert done.returncode == 1
    assert "huge.png' is 40000 x 40000 pixels; the longer side may be at most 16384 pixels" in done.stderr
    bmp = tmp_path / "huge.bmp"
    bmp.write_bytes(b"BM" + struct.pack("<IHHI", 0, 0, 0, 54) +
                    struct.pack("<IiiHHIIiiII", 40, 40000, 40000, 1, 24, 0, 0, 2835, 2835, 0, 0) + bytes(64))
    done = run_cli(cli, "solve", bmp, ROBOT, "-o", tmp_path / "x.json")
    assert done.returncode == 1, done.stderr
    assert "huge.bmp' is too large to decode" in done.stderr


def test_tiny_and_featureless_pictures_are_refused_for_what_they_are(cli, tmp_path):
    one = tmp_path / "one.png"
    write_png_rgba(one, np.full((1, 1, 4), 255, np.uint8))
    done = run_cli(cli, "solve", one, ROBOT, "-o", tmp_path / "x.json")
    assert done.returncode == 1
    assert "one.png' is 1 x 1 pixels: too small for a shape" in done.stderr  # not "every pixel is transparent"
    plain = tmp_path / "plain.png"
    write_png_rgba(plain, np.full((64, 64, 4), 255, np.uint8))
    done = run_cli(cli, "solve", plain, ROBOT, "-o", tmp_path / "x.json")
    assert done.returncode == 1
    assert "plain.png' has no shape: it has no transparency and every pixel is the colour of its border" in done.stderr


# --- the stages before the search: cancellation and the time limit ----------------

def test_reading_the_pictures_can_be_cancelled_and_counts_against_the_time_limit(native):
    calls = []

    def cancel_at_once(fraction, best):
        calls.append(fraction)
        return False

    with pytest.raises(native.PopupError, match="cancelled while reading the pictures"):
        native.solve(str(CAR), str(ROBOT), progress=cancel_at_once)
    assert calls == [0.0]  # asked once the source was read, before the search began
    # A limit shorter than the reading itself: refused, saying why, rather than searching past it.
    with pytest.raises(native.PopupError, match="ran out while reading the pictures"):
        native.solve(str(CAR), str(ROBOT), time_limit=1e-6)
