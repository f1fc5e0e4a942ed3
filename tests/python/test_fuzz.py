"""Fuzz: mutated design files through check, simulate, paint and blueprint.

Kinds of mutation a hostile user tries (deep nesting, numbers past double
range, integers past 32 bits, pages and textures of absurd sizes, trees
larger than solve makes, moved slits, truncated or corrupted text) and random
ones (a random member replaced, removed or duplicated), all from one fixed
seed. Every run must end by itself with exit 0 or 1 (never a signal, never
exit 3, the internal error), and every refusal must be one sentence naming
its place: the design file, and where in it, or the file it could not use."""
import copy
import json
import os
import random
import re
import subprocess

from conftest import ROOT, load

SEED = 13
COUNT = 300
DESIGNS = ROOT / "blend_samples" / "designs"
PICTURES = ROOT / "blend_samples" / "pictures"
# Cheap settings: the fuzz looks for crashes, not for quality.
COMMANDS = {
    "check": lambda design, out: ["check", design, "--max-step", "5"],
    "simulate": lambda design, out: ["simulate", design, "-o", out + ".json", "--max-step", "20"],
    "paint": lambda design, out: ["paint", design, "-o", out + ".json", "--dpi", "10"],
    "blueprint": lambda design, out: ["blueprint", design, "-o", out + ".pdf", "--svg", out + ".svg", "--dpi", "30"],
}


def with_pictures(design):
    design["patterns"] = {"source": {"path": str(PICTURES / "disk.png"), "bounds": [-95, -95, 95, 95]},
                          "target": {"path": str(PICTURES / "square.png"), "bounds": [-95, -95, 95, 95]}}
    return design


def base_designs(cli, folder):
    """Examples with pictures, so that paint and the textured blueprint run
    too: simulated (patches, hinges, slits and a motion of 64 states to
    mutate), bare (the tree only: its mutations reach the mechanism, its
    checks, paint and blueprint), and painted (textures)."""
    bases = []
    for name in ("pm_root", "sm_on_pm", "ep_on_vm"):
        out = folder / ("base_" + name + ".json")
        subprocess.run([cli, "simulate", DESIGNS / (name + ".json"), "-o", out, "--max-step", "1000"], check=True,
                       capture_output=True)
        bases.append(with_pictures(load(out)))
    for name in ("pm_on_vm_inner", "sm_on_vm", "five_mechanisms"):
        bases.append(with_pictures(load(DESIGNS / (name + ".json"))))
    unpainted, painted = folder / "base_unpainted.json", folder / "base_painted.json"
    unpainted.write_text(json.dumps(bases[1]))
    subprocess.run([cli, "paint", unpainted, "-o", painted, "--dpi", "10"], check=True, capture_output=True)
    bases.append(load(painted))
    return bases


def paths_of(node, prefix=()):
    """Every member and element of a JSON value, as paths of keys and indices."""
    yield prefix
    if isinstance(node, dict):
        for key, value in node.items():
            yield from paths_of(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node[:8]):  # the first few of long arrays suffice
            yield from paths_of(value, prefix + (i,))


def set_at(design, path, value):
    node = design
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


def get_at(design, path):
    for key in path:
        design = design[key]
    return design


HOSTILE_NUMBERS = [2 ** 32, 2 ** 32 + 2, 2 ** 63, 2 ** 64 - 1, -2 ** 31 - 1, -1, 0, 1e300, -1e300, 1e-300, 1e9,
                   0.5, 1000000]
HOSTILE_VALUES = HOSTILE_NUMBERS + [None, True, "x", "", [], {}, [1, 2], {"a": 1}, [[[]]]]
TEXT_NUMBERS = ["1e400", "-1e400", "9" * 5000, "1e-400", "-0", "1E+308"]


def targeted(rng, design):
    """One of the mutations the issue lists; returns text (None: dump `design`)."""
    kind = rng.randrange(11)
    if kind == 0:  # deep nesting in a free-form member
        depth = rng.choice([65, 1000, 60000])
        member = rng.choice(["refinement", "solve", "options", "alternatives"])
        text = json.dumps({k: v for k, v in design.items() if k != member})
        return text[:-1] + ', "%s": %s%s}' % (member, "[" * depth, "]" * depth)
    if kind == 1:  # a number past double range, or thousands of digits
        text = json.dumps(design)
        spots = [m.start() for m in re.finditer(r"(?<=[:\[ ])-?\d+(\.\d+)?(e[-+]?\d+)?(?=[,\]}])", text)]
        at = rng.choice(spots)
        end = re.match(r"-?[\d.e+-]+", text[at:]).end() + at
        return text[:at] + rng.choice(TEXT_NUMBERS) + text[end:]
    if kind == 2:  # an integer past 32 bits where the file holds a whole number
        nodes = design["linkage_tree"]["nodes"]
        node = rng.randrange(len(nodes))
        key = rng.choice(["parent", "host_patch", "parent_hinge", "slit_patch", "id"])
        nodes[node][key] = rng.choice([2 ** 32, 2 ** 32 + 2, 2 ** 63, 2 ** 64 - 1, -2 ** 32])
    elif kind == 3:
        design["version"] = rng.choice([2 ** 32 + 1, 2 ** 64 - 1, -1, 1.0, "1"])
    elif kind == 4:  # pages of absurd sizes
        design["page"][rng.choice(["width", "height"])] = rng.choice([1e300, 1e-300, 1, 0, -210, 100000])
    elif kind == 5:  # a tree larger than solve makes
        nodes = design["linkage_tree"]["nodes"]
        while len(nodes) < rng.choice([18, 69]):
            nodes.append({"id": len(nodes), "type": "EP", "parent": 0, "linkage": "extended", "host_patch": 1,
                          "parameters": [0, 0, 10, 0, 0, 10]})
    elif kind == 6 and design.get("slits"):  # slit lines moved far from the tree's
        design["slits"][0]["line"][rng.randrange(2)][rng.randrange(2)] += rng.choice([1000, 1e-3, 1e6])
    elif kind == 7 and design.get("textures"):  # textures of absurd sizes and places
        texture = rng.choice(design["textures"])
        texture[rng.choice(["size", "origin"])] = [rng.choice([1e9, -1e9, 0, 1e-9, 5000]), 10]
    elif kind == 8:  # a parameter far out
        node = rng.choice(design["linkage_tree"]["nodes"])
        node["parameters"][rng.randrange(len(node["parameters"]))] = rng.choice([1e9, -1e9, 1e300, 5000, 0])
    elif kind == 9:  # truncated text
        text = json.dumps(design)
        return text[:rng.randrange(1, len(text))]
    else:  # corrupted bytes
        text = bytearray(json.dumps(design).encode())
        for _ in range(rng.randrange(1, 6)):
            text[rng.randrange(len(text))] = rng.randrange(256)
        return text.decode("utf-8", errors="replace")
    return None


def random_mutation(rng, design):
    """A random member replaced, removed, duplicated or emptied."""
    for _ in range(rng.randrange(1, 4)):
        path = rng.choice([p for p in paths_of(design) if p])
        action = rng.randrange(4)
        parent = get_at(design, path[:-1])
        if action == 0:
            set_at(design, path, copy.deepcopy(rng.choice(HOSTILE_VALUES)))
        elif action == 1:
            del parent[path[-1]]
        elif action == 2 and isinstance(parent, list):
            parent.insert(path[-1], copy.deepcopy(parent[path[-1]]))
        else:
            value = get_at(design, path)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                set_at(design, path, value * rng.choice([-1, 1e6, 1e-6, 1.0001]) + rng.choice([0, 1, 1000]))
            elif isinstance(value, (list, dict)):
                set_at(design, path, type(value)())
    return None


def mutants(bases):
    rng = random.Random(SEED)
    for i in range(COUNT):
        design = copy.deepcopy(rng.choice(bases))
        text = targeted(rng, design) if i % 2 == 0 else random_mutation(rng, design)
        yield text if text is not None else json.dumps(design)


def run_all(cli, jobs, folder):
    """Runs every command line, each in a process forked from one runner
    (popup-book-forks: loading popup-book's libraries takes longer than most
    of these runs); returns (args, outcome, stdout, stderr) per job."""
    runner = os.path.join(os.path.dirname(cli), "popup-book-forks")
    lines = []
    for i, args in enumerate(jobs):
        assert not any("\t" in str(a) for a in args)
        lines.append("\t".join([str(folder / ("err%04d.txt" % i))] + [str(a) for a in args]))
    done = subprocess.run([runner, str(max(2, os.cpu_count() or 2))], input="\n".join(lines) + "\n",
                          capture_output=True, text=True, timeout=600, check=True)
    outcomes = done.stdout.split("\n")[:len(jobs)]
    # Strict: a message must be text (the designs are written as UTF-8).
    return [(args, outcome, (folder / ("err%04d.txt" % i)).read_bytes().decode())
            for i, (args, outcome) in enumerate(zip(jobs, outcomes))]


def test_mutated_designs_never_crash_and_every_refusal_names_its_place(cli, tmp_path):
    bases = base_designs(cli, tmp_path)
    jobs = []
    for i, text in enumerate(mutants(bases)):
        design = tmp_path / ("mutant%03d.json" % i)
        design.write_text(text)
        for name, command in COMMANDS.items():
            jobs.append(command(str(design), str(tmp_path / ("out%03d_%s" % (i, name)))))
    results = run_all(cli, jobs, tmp_path)

    problems, refusals = [], 0
    for args, outcome, stderr in results:
        design = args[1]
        if outcome not in ("exit 0", "exit 1"):
            problems.append("%s: %s: %s" % (" ".join(args), outcome, stderr.strip()[:300]))
            continue
        if outcome == "exit 1" and args[0] == "check" and not stderr:
            continue  # a design that reads but fails its checks: reported on stdout, not refused
        if outcome == "exit 1":
            refusals += 1
            message = stderr.strip()
            # One sentence from popup-book that names its place: the design
            # file (and where in it), or the file it could not use.
            names_place = os.path.basename(design) in message or re.search(r"'[^']+'", message)
            if not (message.startswith("popup-book: ") and "\n" not in message and names_place):
                problems.append("%s: the refusal does not name its place: %s" % (" ".join(args), message[:300]))
            if "internal error" in message or "json.exception" in message:
                problems.append("%s: raw internals: %s" % (" ".join(args), message[:300]))
    assert not problems, "\n".join(problems[:20])
    assert len(results) == 4 * COUNT
    assert refusals > COUNT  # most mutants are refused; the test would see a reader that accepts anything
