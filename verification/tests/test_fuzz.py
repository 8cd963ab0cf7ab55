"""Fuzzed case and study files (issue 19 item 2; ctest `fuzz_input_files`, label unit).

A seeded, reproducible generator of mutants of the shipped case files (cases/*.toml) and study files
(verification/studies/*.toml). Every mutant must either run (exit 0, or 3 for a breakdown) or be
refused with exit 2 and a message `fvpm: error: <the mutant's path>: key '<key>': <reason>` (or, for
a file that is not TOML, `<path>: TOML syntax error at line L, column C: ...`), leaving no output
file. A signal (crash), a timeout (hang), exit 1, an uncaught exception (abort) or an exit 2 that
leaves a file is a failure.

Seed: FUZZ_SEED below (override with the environment variable FVPM_FUZZ_SEED). On failure the test
prints the seed, each failing mutant's name, kind, description, command and output, and keeps the
mutant files in FVPM_FUZZ_KEEP (if set; with outcomes.txt, one line per mutant) so that a failure
can be reproduced by hand. The mutants depend on the text of the shipped files: the seed reproduces
them at a given commit.

Mutant kinds (case files; the same text-level edits for the study files, without the wall kinds):
  wrong_type     a value replaced by one of another TOML type (string, boolean, array, inline table,
                 date; a number written as a string)
  nan            a value (or one coordinate of a wall vertex) replaced by nan
  inf            ... by +inf or -inf
  huge           ... by 1e30, 1e300 or 1.8e308, or for an integer by 2^63 - 1, 2^31 + 1 or 1e12
  tiny           ... by 1e-30, 1e-300 or 5e-324 (the smallest denormal); 1 for an integer
  zero           ... by 0 (0.0 for a float)
  negative       ... by minus its value (-1 for zero, false or a string)
  drop_key       a key = value line removed
  duplicate_key  a key = value line repeated (TOML forbids it)
  unknown_key    a key added to a table, a key misspelt, or an unknown table added
  truncated      the file cut at a random byte
  garbage        random bytes written over or into the file at a random place
  wall_*         (cases with [[walls]]): too_few (0 or 1 vertex), repeated (a vertex twice in a row
                 or a wall's vertex list repeated), self_intersection (a segment replaced by a Z
                 whose diagonals cross), wrong_side (a wall's vertices reversed: the fluid on the
                 wrong side), outside (a vertex moved far outside the tank), open (a wall dropped:
                 the loop is not closed), bad_vertex (a vertex of 1 or 3 numbers, or a string)
  outside_tank   (tank cases) a position beyond the tank: the column, gate, a pressure sensor or a
                 level gauge outside the tank, the liquid above the ceiling, a region box outside
How --set interacts: a case mutant runs with `--set time.end=<tiny>` and a coarse
`--set discretisation.nx=<n>` so that it takes one or a few steps. An override replaces the key in
the file, so neither is passed when the mutated key is that key (time.end or discretisation.nx: the
mutant's value, or the default of a dropped key, is then what runs). A time.end mutant that
would be a valid long run (a huge end time) is not generated: a valid long run is no input error.
The study mutants run
`fvpm study MUTANT.toml --dry-run`, which parses the study and loads every run's case.

Run time: 12-55 s wall with two mutants at a time (OMP_NUM_THREADS=1), depending on the load of the
shared 2-core machine; about 19 s of CPU.
"""
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

SOURCE_DIR = Path(os.environ.get("FVPM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("FVPM_BINARY", str(SOURCE_DIR / "build" / "fvpm"))
FUZZ_SEED = int(os.environ.get("FVPM_FUZZ_SEED", "20261223"))
CASE_MUTANTS = 330
STUDY_MUTANTS = 120
WORKERS = 2
TIMEOUT = 30.0  # seconds per mutant; the slowest valid mutant takes about 2 s
TINY_END = "1e-6"  # a step or two in every case's time unit

# Coarse resolution per case file: the fewest particles every check of the shipped file accepts.
COARSE_NX = {
    "couette": 8,
    "dam_break": 15,  # the lifted gate must stay R below the ceiling: R = 1.2 L / nx < 0.1 L
    "dam_break_koshizuka": 10,
    "hydrostatic_tank": 10,
    "lid_driven_cavity": 20,
    "lid_driven_cavity_complex": 50,  # the baffle must be thicker than 2R (>= 46, see the file)
    "oscillating_tank": 20,
    "taylor_green": 16,
}
# Study files whose dry run loads many large cases (seconds each): fewer mutants.
# taylor_green_convergence_mach_scaled: its dry run loads four 400^2 cases (25 s, near TIMEOUT), so no
# mutants; its reduced variant has the same tables ([linked] included) and is fuzzed.
SLOW_STUDIES = {"taylor_green_convergence": 1, "lid_driven_cavity_complex_methods": 3,
                "lid_driven_cavity_complex_resolution": 3, "lid_driven_cavity_complex_long": 3,
                "lid_driven_cavity_methods_100": 3, "taylor_green_methods": 3,
                "taylor_green_convergence_mach_scaled": 0}

VALUE_KINDS = ["wrong_type", "nan", "inf", "huge", "tiny", "zero", "negative"]
TEXT_KINDS = ["drop_key", "duplicate_key", "unknown_key", "truncated", "garbage"]
WALL_KINDS = ["wall_too_few", "wall_repeated", "wall_self_intersection", "wall_wrong_side", "wall_outside",
              "wall_open", "wall_bad_vertex"]


# ---------------------------------------------------------------------------------------------------
# A line-level view of a TOML file: the key = value entries with their full dotted keys and lines.

@dataclass
class Entry:
    key: str  # full dotted key, arrays of tables by index: "walls.0.vertices", "set.time.end"
    raw_key: str  # as written ("nx", "\"time.end\"")
    first: int  # first and last line of the entry
    last: int
    value: object  # the parsed value (tomllib)
    table: str  # the enclosing table header ("" at the top)


def _strip_comment(line):
    """The line without its comment (a '#' outside strings)."""
    out, quote = [], None
    for c in line:
        if quote:
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            break
        out.append(c)
    return "".join(out)


def _depth(text):
    d, quote = 0, None
    for c in _strip_comment(text):
        if quote:
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c in "[{":
            d += 1
        elif c in "]}":
            d -= 1
    return d


def scan(text):
    lines = text.split("\n")
    entries, table, counts, i = [], "", {}, 0
    while i < len(lines):
        s = lines[i].strip()
        if s.startswith("[["):
            name = s[2:s.index("]]")].strip()
            counts[name] = counts.get(name, -1) + 1
            table = f"{name}.{counts[name]}"
        elif s.startswith("["):
            table = s[1:s.index("]")].strip()
        else:
            m = re.match(r'\s*("[^"]*"|[A-Za-z0-9_-]+)\s*=(.*)', lines[i])
            if m:
                j, depth = i, _depth(m.group(2))
                while depth > 0 and j + 1 < len(lines):
                    j += 1
                    depth += _depth(lines[j])
                raw = m.group(1)
                body = "\n".join([m.group(2)] + lines[i + 1:j + 1])
                value = tomllib.loads("v =" + body)["v"]
                key = raw.strip('"')
                entries.append(Entry(f"{table}.{key}" if table else key, raw, i, j, value, table))
                i = j
        i += 1
    return lines, entries


def toml_literal(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_literal(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f'"{k}" = {toml_literal(x)}' for k, x in v.items()) + " }"
    raise TypeError(v)


def replace_entry(lines, e, literal):
    return lines[:e.first] + [f"{e.raw_key} = {literal}"] + lines[e.last + 1:]


# ---------------------------------------------------------------------------------------------------
# Mutants.

@dataclass
class Mutant:
    name: str
    source: Path  # the shipped file
    kind: str
    what: str  # human-readable description
    data: bytes
    key: str = ""  # the mutated key when the mutation targets one value
    must_name_key: bool = False  # a refusal must then name `key` (an invalid value of that key)
    overrides: list = field(default_factory=list)


def wrong_type_literal(rng, v):
    choices = ['"fuzz"', "true", "[1, 2]", "{ a = 1 }", "1979-05-27"]
    if isinstance(v, bool):
        choices.remove("true")
        choices.append("1")
    elif isinstance(v, (int, float)):
        choices.append(f'"{v}"')
    elif isinstance(v, str):
        choices.remove('"fuzz"')
        choices.append("42")
    elif isinstance(v, list):
        choices.remove("[1, 2]")
        choices.append("3.5")
    return rng.choice(choices)


def value_literal(rng, kind, v):
    """The replacement of value v for a value kind; None if the kind does not apply."""
    if kind == "wrong_type":
        return wrong_type_literal(rng, v)
    if kind == "nan":
        return rng.choice(["nan", "-nan", "+nan"])
    if kind == "inf":
        return rng.choice(["inf", "-inf", "+inf"])
    if kind == "huge":
        if isinstance(v, int) and not isinstance(v, bool):
            return rng.choice(["9223372036854775807", "2147483649", "1000000000000"])
        return rng.choice(["1e300", "1.7976931348623157e308", "1e30"])
    if kind == "tiny":
        if isinstance(v, int) and not isinstance(v, bool):
            return "1"
        return rng.choice(["1e-300", "5e-324", "1e-30"])
    if kind == "zero":
        return "0.0" if isinstance(v, float) else "0"
    if kind == "negative":
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v != 0:
            return toml_literal(-v)
        return rng.choice(["-1", "-1.0", "-1e-9"])
    raise ValueError(kind)


def numeric_leaves(v, path=()):
    """Paths of the numbers inside an array value (for values like walls' vertices or region boxes)."""
    if isinstance(v, list):
        for k, x in enumerate(v):
            yield from numeric_leaves(x, path + (k,))
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        yield path


def set_path(v, path, new):
    if not path:
        return new
    v = list(v)
    v[path[0]] = set_path(v[path[0]], path[1:], new)
    return v


def overrides_for(stem, mutated_keys):
    ov = []
    if "time.end" not in mutated_keys:
        ov.append(f"time.end={TINY_END}")
    if "discretisation.nx" not in mutated_keys:
        ov.append(f"discretisation.nx={COARSE_NX[stem]}")
    return ov


def mutate_value(rng, src, text, kind, is_case):
    lines, entries = scan(text)
    candidates = [e for e in entries if not (is_case and kind == "huge" and e.key == "time.end")]
    e = rng.choice(candidates)
    v = e.value
    leaves = list(numeric_leaves(v)) if isinstance(v, list) else []
    if leaves and kind != "wrong_type" and rng.random() < 0.7:  # one number inside an array
        path = rng.choice(leaves)
        lit = value_literal(rng, kind, _get(v, path))
        marker = "@@FUZZ@@"
        new = toml_literal(set_path(v, path, marker)).replace(f'"{marker}"', lit)
        what = f"{e.key}{list(path)} = {lit}"
    else:
        new = value_literal(rng, kind, v)
        what = f"{e.key} = {new}"
    data = "\n".join(replace_entry(lines, e, new)).encode()
    return data, e.key, what


def _get(v, path):
    for k in path:
        v = v[k]
    return v


def mutate_text(rng, text, kind):
    lines, entries = scan(text)
    if kind == "drop_key":
        e = rng.choice(entries)
        return "\n".join(lines[:e.first] + lines[e.last + 1:]).encode(), e.key, f"dropped {e.key}"
    if kind == "duplicate_key":
        e = rng.choice(entries)
        block = lines[e.first:e.last + 1]
        return "\n".join(lines[:e.last + 1] + block + lines[e.last + 1:]).encode(), e.key, f"{e.key} twice"
    if kind == "unknown_key":
        r = rng.random()
        if r < 0.4:
            e = rng.choice(entries)
            name = rng.choice(["fuzz_unknown", "Nx", "end_time", "type2"])
            new = lines[:e.last + 1] + [f"{name} = 1"] + lines[e.last + 1:]
            key = f"{e.table}.{name}" if e.table else name
            return "\n".join(new).encode(), key, f"unknown key {key}"
        if r < 0.7:
            e = rng.choice(entries)
            bad = e.raw_key.strip('"') + "s"
            raw = f'"{bad}"' if e.raw_key.startswith('"') else bad
            new = lines[:e.first] + [f"{raw} = " + lines[e.first].split("=", 1)[1]] + lines[e.first + 1:]
            key = f"{e.table}.{bad}" if e.table else bad
            return "\n".join(new).encode(), key, f"misspelt {e.key} as {key}"
        return (text + "\n[fuzz_table]\nvalue = 1\n").encode(), "fuzz_table.value", "unknown table [fuzz_table]"
    data = text.encode()
    if kind == "truncated":
        cut = rng.randrange(0, len(data))
        return data[:cut], "", f"truncated at byte {cut} of {len(data)}"
    if kind == "garbage":
        n = rng.randint(1, 24)
        junk = bytes(rng.randrange(256) for _ in range(n))
        pos = rng.randrange(0, len(data))
        if rng.random() < 0.5:
            return data[:pos] + junk + data[pos:], "", f"{n} random bytes inserted at byte {pos}"
        return data[:pos] + junk + data[pos + n:], "", f"{n} bytes at byte {pos} overwritten with random bytes"
    raise ValueError(kind)


def mutate_walls(rng, text, kind):
    lines, entries = scan(text)
    walls = [e for e in entries if re.fullmatch(r"walls\.\d+\.vertices", e.key)]
    e = rng.choice(walls)
    v = [list(p) for p in e.value]
    if kind == "wall_too_few":
        new, what = (v[:1], "one vertex") if rng.random() < 0.6 else ([], "no vertices")
    elif kind == "wall_repeated":
        if rng.random() < 0.6:
            k = rng.randrange(len(v))
            new, what = v[:k + 1] + [v[k]] + v[k + 1:], f"vertex {k} twice in a row"
        else:
            new, what = v + v, "the vertex list twice"
    elif kind == "wall_self_intersection":
        # Segment k = A B becomes the Z A, B', A', B (A and B moved 0.3 |AB| towards the fluid),
        # whose two diagonals cross. (Swapping two vertices does not always cross: in a zigzag it
        # gives another simple polyline.)
        k = rng.randrange(len(v) - 1)
        (ax, ay), (bx, by) = v[k], v[k + 1]
        px, py = -(by - ay) * 0.3, (bx - ax) * 0.3  # the left normal: towards the fluid
        new = v[:k + 1] + [[bx + px, by + py], [ax + px, ay + py]] + v[k + 1:]
        what = f"segment {k} replaced by a Z whose diagonals cross"
    elif kind == "wall_wrong_side":
        new, what = v[::-1], "vertices reversed (fluid on the right)"
    elif kind == "wall_outside":
        k = rng.randrange(len(v))
        far = rng.choice([[5.0, 5.0], [-3.0, 0.5], [v[k][0] * 100.0, v[k][1] * 100.0 + 7.0], [1e6, -1e6]])
        new, what = v[:k] + [far] + v[k + 1:], f"vertex {k} moved to {far}"
    elif kind == "wall_open":
        idx = int(e.key.split(".")[1])
        start = [x for x in entries if x.table == f"walls.{idx}"]
        first = min(x.first for x in start) - 1  # the [[walls]] header line
        last = max(x.last for x in start)
        return "\n".join(lines[:first] + lines[last + 1:]).encode(), "walls", f"wall {idx} dropped"
    elif kind == "wall_bad_vertex":
        k = rng.randrange(len(v))
        bad = rng.choice([[v[k][0]], v[k] + [0.0], "corner"])
        new, what = v[:k] + [bad] + v[k + 1:], f"vertex {k} = {bad}"
    else:
        raise ValueError(kind)
    data = "\n".join(replace_entry(lines, e, toml_literal(new))).encode()
    return data, e.key, f"{e.key}: {what}"


# Positions beyond the tank, per tank case: (key, a value outside).
def outside_tank_edits(stem):
    if stem.startswith("dam_break"):
        return [("column.length", 50.0), ("column.height", 40.0), ("gate.height", 30.0), ("gate.lift", 30.0),
                ("pressure_sensors.0.height", 10.0), ("pressure_sensors.1.size", 10.0),
                ("level_gauges.2.x", 20.0), ("level_gauges.0.x", -1.0)]
    if stem == "hydrostatic_tank":
        return [("tank.height", 0.5), ("tank.height", 1.01), ("tank.width", 0.01)]
    if stem == "oscillating_tank":
        return [("tank.depth", 2.0), ("tank.height", 0.2), ("forcing.amplitude", 0.9)]
    if stem == "lid_driven_cavity_complex":
        return [("regions.0.box", [2.0, 3.0, 2.0, 3.0]), ("regions.1.box", [0.1, 0.0, 0.3, 0.7])]
    return []


def mutate_outside(rng, stem, text):
    lines, entries = scan(text)
    key, value = rng.choice(outside_tank_edits(stem))
    by_key = {e.key: e for e in entries}
    if key in by_key:
        new = replace_entry(lines, by_key[key], toml_literal(value))
    else:  # the key is not in the file (a default): add it to its table
        table, name = key.rsplit(".", 1)
        new = lines + [f"[{table}]", f"{name} = {toml_literal(value)}"]
    return "\n".join(new).encode(), key, f"{key} = {value} (outside the tank)"


def case_kinds(stem, text):
    kinds = VALUE_KINDS + TEXT_KINDS
    if "[[walls]]" in text:
        kinds = kinds + WALL_KINDS
    if outside_tank_edits(stem):
        kinds = kinds + ["outside_tank"]
    return kinds


def make_mutant(rng, src, kind, is_case, serial):
    text = src.read_text()
    stem = src.stem
    key, must_name = "", False
    if kind in VALUE_KINDS:
        data, key, what = mutate_value(rng, src, text, kind, is_case)
        # A value of the wrong type, nan or inf can only be refused at its own key.
        must_name = kind in ("wrong_type", "nan", "inf")
    elif kind in TEXT_KINDS:
        data, key, what = mutate_text(rng, text, kind)
    elif kind in WALL_KINDS:
        data, key, what = mutate_walls(rng, text, kind)
    else:
        data, key, what = mutate_outside(rng, stem, text)
    m = Mutant(f"{serial:04d}_{stem}_{kind}", src, kind, what, data, key, must_name)
    if is_case:
        # The mutated key (changed, dropped or repeated) is not overridden.
        m.overrides = overrides_for(stem, [key] if key in ("time.end", "discretisation.nx") else [])
    return m


def generate(seed):
    rng = random.Random(seed)
    cases = sorted((SOURCE_DIR / "cases").glob("*.toml"))
    studies = sorted((SOURCE_DIR / "verification" / "studies").glob("*.toml"))
    mutants = []
    # Case files: the kinds in turn, each on the files in turn (every file sees every kind it has).
    plan = []
    for src in cases:
        text = src.read_text()
        plan += [(src, k) for k in case_kinds(src.stem, text)]
    while len(mutants) < CASE_MUTANTS:
        for src, kind in plan:
            if len(mutants) >= CASE_MUTANTS:
                break
            mutants.append(make_mutant(rng, src, kind, True, len(mutants)))
    # Study files: the slow ones get at most SLOW_STUDIES[stem] mutants.
    budget = {s.stem: SLOW_STUDIES.get(s.stem, 10**6) for s in studies}
    kinds = VALUE_KINDS + TEXT_KINDS
    n = 0
    while n < STUDY_MUTANTS:
        for src in studies:
            if n >= STUDY_MUTANTS or budget[src.stem] == 0:
                continue
            budget[src.stem] -= 1
            kind = kinds[n % len(kinds)]
            mutants.append(make_mutant(rng, src, kind, False, len(mutants)))
            n += 1
    return mutants


# ---------------------------------------------------------------------------------------------------
# Running a mutant and judging the outcome.

def study_tree(root):
    """root/verification/studies/ for the mutants, with the paths the study files refer to."""
    (root / "verification" / "studies").mkdir(parents=True)
    os.symlink(SOURCE_DIR / "cases", root / "cases")
    for name in ("tolerances.toml", "reference"):
        os.symlink(SOURCE_DIR / "verification" / name, root / "verification" / name)


SYNTAX = re.compile(r"TOML syntax error at line \d+, column \d+")


def judge(m, path, proc, out_dir):
    """'' if the outcome is allowed, else why not."""
    rc, err = proc.returncode, proc.stderr
    left = sorted(p.name for p in out_dir.iterdir())
    if rc < 0:
        return f"killed by signal {-rc}"
    if rc in (0, 3):
        if "terminate called" in err:
            return "uncaught exception"
        return ""
    if rc != 2:
        return f"exit {rc}"
    if left:
        return f"exit 2 but left {left}"
    first = err.strip().splitlines()[0] if err.strip() else ""
    prefix = f"fvpm: error: {path}: "
    if not first.startswith(prefix):
        return "exit 2 without a message naming the file"
    rest = first[len(prefix):]
    if not (rest.startswith("key '") or SYNTAX.match(rest)):
        return "exit 2 without the key (or the line of a syntax error)"
    if m.must_name_key and SYNTAX.match(rest) is None:
        last = m.key.split(".")[-1]
        if last not in rest.split(":", 1)[0] and f"'{m.key}" not in rest:
            return f"exit 2 naming another key than {m.key}"
    return ""


def run_mutant(m, root, is_case):
    sub = root / ("cases_mutants" if is_case else "verification/studies")
    path = sub / f"{m.name}.toml"
    path.write_bytes(m.data)
    out_dir = root / "out" / m.name  # the working directory: anything written lands here
    out_dir.mkdir(parents=True)
    if is_case:
        cmd = [BINARY, "run", str(path), "--out", str(out_dir / "run.h5"), "--quiet"]
        for o in m.overrides:
            cmd += ["--set", o]
    else:
        cmd = [BINARY, "study", str(path), "--dry-run"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    try:
        proc = subprocess.run(cmd, cwd=out_dir, capture_output=True, text=True, errors="replace",
                              timeout=TIMEOUT, env=env)
    except subprocess.TimeoutExpired:
        return m, cmd, None, f"timeout after {TIMEOUT:g} s"
    why = judge(m, path, proc, out_dir)
    shutil.rmtree(out_dir)
    return m, cmd, proc, why


def test_judge_rejects_every_bad_outcome(tmp_path):
    """The judge itself: each outcome the brief forbids is a failure, the allowed ones are not."""
    path = tmp_path / "m.toml"
    m = Mutant("m", path, "nan", "x", b"", key="physics.length", must_name_key=True)
    ok = f"fvpm: error: {path}: key 'physics.length': expected a finite number, got nan\n"

    def outcome(rc, err, leave=False):
        out = tmp_path / f"out{rc}{len(err)}{leave}"
        out.mkdir()
        if leave:
            (out / "run.h5").write_bytes(b"")
        return judge(m, path, subprocess.CompletedProcess([], rc, "", err), out)

    assert outcome(0, "") == "" and outcome(3, "fvpm: run stopped") == "" and outcome(2, ok) == ""
    assert outcome(2, f"fvpm: error: {path}: TOML syntax error at line 3, column 1: x") == ""
    assert "signal" in outcome(-11, "")
    assert "signal" in outcome(-6, "terminate called after throwing an instance of 'std::length_error'")
    assert outcome(1, "fvpm: error: disk full") == "exit 1"
    assert "left" in outcome(2, ok, leave=True)
    assert "naming the file" in outcome(2, "fvpm: error: key 'physics.length': bad\n")
    assert "key" in outcome(2, f"fvpm: error: {path}: something went wrong\n")
    assert "another key" in outcome(2, f"fvpm: error: {path}: key 'physics.velocity': bad\n")


def test_unmutated_files_run(tmp_path):
    """The harness's own settings are valid: every shipped case runs with the overrides a mutant
    gets (so a refused mutant is refused for its mutation), every shipped study passes --dry-run."""
    for src in sorted((SOURCE_DIR / "cases").glob("*.toml")):
        cmd = [BINARY, "run", str(src), "--out", str(tmp_path / f"{src.stem}.h5"), "--quiet"]
        for o in overrides_for(src.stem, []):
            cmd += ["--set", o]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT,
                              env=dict(os.environ, OMP_NUM_THREADS="1"))
        assert proc.returncode == 0, f"{' '.join(cmd)}: exit {proc.returncode}\n{proc.stderr}"
    for src in sorted((SOURCE_DIR / "verification" / "studies").glob("*.toml")):
        if src.stem in SLOW_STUDIES:
            continue  # seconds each; their mutants still run
        proc = subprocess.run([BINARY, "study", str(src), "--dry-run"], capture_output=True, text=True,
                              timeout=TIMEOUT, cwd=tmp_path, env=dict(os.environ, OMP_NUM_THREADS="1"))
        assert proc.returncode == 0, f"{src}: exit {proc.returncode}\n{proc.stderr}"


def test_fuzzed_input_files():
    mutants = generate(FUZZ_SEED)
    n_case = sum(1 for m in mutants if m.source.parent.name == "cases")
    assert n_case >= 300 and len(mutants) - n_case >= 100
    keep = os.environ.get("FVPM_FUZZ_KEEP")
    root = Path(keep) if keep else Path(tempfile.mkdtemp(prefix="fvpm_fuzz_"))
    root.mkdir(parents=True, exist_ok=True)
    (root / "cases_mutants").mkdir(exist_ok=True)
    if not (root / "verification").exists():
        study_tree(root)
    try:
        with ThreadPoolExecutor(WORKERS) as pool:
            results = list(pool.map(lambda m: run_mutant(m, root, m.source.parent.name == "cases"), mutants))
    finally:
        if not keep:
            shutil.rmtree(root, ignore_errors=True)
    # The table of outcomes by kind (printed with -s, and on failure).
    table = {}
    for m, _, proc, why in results:
        row = table.setdefault((m.source.parent.name, m.kind), [0, 0, 0, 0])
        row[0] += 1
        if why:
            row[3] += 1
        elif proc.returncode == 2:
            row[1] += 1
        else:
            row[2] += 1
    print(f"\nfuzz seed {FUZZ_SEED}: {len(mutants)} mutants ({n_case} case, {len(mutants) - n_case} study)")
    print(f"{'files':<8} {'kind':<24} {'mutants':>7} {'refused':>7} {'ran':>7} {'failed':>7}")
    for (where, kind), (n, refused, ran, failed) in sorted(table.items()):
        print(f"{where:<8} {kind:<24} {n:>7} {refused:>7} {ran:>7} {failed:>7}")
    if keep:  # every outcome, for a reader of the kept mutants
        with open(root / "outcomes.txt", "w") as f:
            for m, _, proc, why in results:
                rc = "timeout" if proc is None else proc.returncode
                msg = "" if proc is None else (proc.stderr.strip().splitlines() or [""])[0]
                f.write(f"{m.name}\t{m.kind}\t{m.what}\texit {rc}\t{why or 'ok'}\t{msg}\n")
    failures = [(m, cmd, proc, why) for m, cmd, proc, why in results if why]
    lines = []
    for m, cmd, proc, why in failures:
        lines.append(f"--- {m.name} ({m.kind}: {m.what}; from {m.source.name}): {why}\n    {' '.join(cmd)}")
        if proc is not None:
            tail = (proc.stderr.strip().splitlines() or [""])[-3:]
            lines += [f"    exit {proc.returncode}: " + " | ".join(tail)]
    report = "\n".join(lines)
    assert not failures, (f"{len(failures)} of {len(mutants)} mutants failed (seed {FUZZ_SEED}; "
                          f"FVPM_FUZZ_SEED={FUZZ_SEED} FVPM_FUZZ_KEEP=DIR keeps the mutants):\n{report}")


if __name__ == "__main__":
    sys.exit(subprocess.call([sys.executable, "-m", "pytest", "-q", "-s", __file__]))
