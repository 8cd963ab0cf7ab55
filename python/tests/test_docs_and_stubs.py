"""Docstrings and type stubs of the fvpm package (ctest label `python`).

Every public name (and every public method and property of its classes) carries a docstring that
help(fvpm) shows; the stubs fvpm/_core.pyi name exactly what the extension exports, with its
parameter names; the package is PEP 561 typed (py.typed, stubs beside the extension). If Debian's
mypy is installed it checks a small user of the package against the stubs (skipped otherwise).
"""
import ast
import builtins
import importlib.util
import inspect
import pydoc
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import fvpm
from fvpm import _core

PACKAGE_DIR = Path(fvpm.__file__).parent
STUBS = PACKAGE_DIR / "_core.pyi"


def own_doc(obj):
    """The docstring without pybind11's generated signature lines ("name(args) -> result")."""
    doc = inspect.cleandoc(obj.__doc__ or "")  # its own, not inherited (inspect.getdoc would inherit)
    name = getattr(obj, "__name__", None)
    lines = doc.splitlines()
    if name and lines and re.match(rf"^{re.escape(name)}\(.*\)( -> .*)?$", lines[0]):
        lines = lines[1:]
    return "\n".join(lines).strip()


def class_members(cls):
    """Public methods and properties a class defines itself (not inherited; __init__ included)."""
    return {k: v for k, v in vars(cls).items() if not k.startswith("_") or k == "__init__"}


def test_all_is_exactly_the_public_names():
    public = {n for n in dir(fvpm) if not n.startswith("_")}
    assert set(fvpm.__all__) == public
    assert len(fvpm.__all__) == len(set(fvpm.__all__))
    # The extension's public names are all re-exported.
    assert {n for n in dir(_core) if not n.startswith("_")} <= public
    assert isinstance(fvpm.__version__, str) and fvpm.__version__


@pytest.mark.parametrize("name", sorted(fvpm.__all__))
def test_every_public_name_has_a_docstring(name):
    obj = getattr(fvpm, name)
    assert len(own_doc(obj)) >= 20, name
    if inspect.isclass(obj) and not issubclass(obj, BaseException):
        members = class_members(obj)
        assert members, name
        for member, value in members.items():
            target = value.fget if isinstance(value, property) and value.__doc__ is None else value
            if isinstance(value, (staticmethod, classmethod)):
                target = getattr(obj, member)
            assert len(own_doc(target)) >= 10, f"{name}.{member}"


def test_help_shows_every_name_and_the_reader():
    text = pydoc.render_doc(fvpm, renderer=pydoc.plaintext)
    for name in fvpm.__all__:
        assert re.search(rf"\b{name}\b", text), name
    assert "open_run(path" in text and "class Run" in text and "class Snapshot" in text
    assert "fvpm._core" in text  # the extension's description follows the package's


def stub_tree():
    return ast.parse(STUBS.read_text(), filename=str(STUBS))


def stub_parameters(node):
    a = node.args
    return [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]


def runtime_parameters(obj):
    """Parameter names from pybind11's signature line "name(a: T, b: T = d) -> R"."""
    first = (obj.__doc__ or "").splitlines()[0]
    inside = first[first.index("(") + 1: first.rindex(")")]
    return re.findall(r"(?:^|, )(\w+):", inside)


def test_stubs_name_exactly_what_the_extension_exports():
    tree = stub_tree()
    top = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top[node.target.id] = node
    stubbed = {n for n in top if not n.startswith("_")} | ({"__version__"} & set(top))
    exported = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    assert stubbed == exported
    for name, node in top.items():
        if name.startswith("_"):
            continue
        obj = getattr(_core, name)
        if isinstance(node, ast.FunctionDef):
            assert callable(obj), name
            assert stub_parameters(node) == runtime_parameters(obj), name
        elif isinstance(node, ast.ClassDef):
            assert inspect.isclass(obj), name
            for base in node.bases:  # the stub's bases are builtins (ValueError, OSError)
                assert issubclass(obj, getattr(builtins, base.id)), name
            if issubclass(obj, BaseException):
                continue
            members = {m.name: m for m in node.body if isinstance(m, ast.FunctionDef)}
            assert set(members) == set(class_members(obj)), name
            for member, m in members.items():
                runtime = vars(obj)[member]
                is_property = any(isinstance(d, ast.Name) and d.id == "property" for d in m.decorator_list)
                assert is_property == isinstance(runtime, property), f"{name}.{member}"
                if not is_property:
                    assert stub_parameters(m) == runtime_parameters(getattr(obj, member)), f"{name}.{member}"


def test_stub_of_the_config_error_attributes():
    # The attributes ConfigError carries at run time are those the stub declares.
    with pytest.raises(fvpm.ConfigError) as info:
        fvpm.Simulation.from_string("[case]\ntype = 'taylor_green'\n", overrides=["discretisation.nx=0"])
    node = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == "ConfigError")
    declared = {s.target.id for s in node.body if isinstance(s, ast.AnnAssign)}
    assert declared == {"file", "key", "reason"}
    for a in declared:
        assert isinstance(getattr(info.value, a), str), a


def test_package_is_typed_and_self_contained():
    names = {p.name for p in PACKAGE_DIR.iterdir()}
    assert {"__init__.py", "_reader.py", "_core.pyi", "py.typed"} <= names
    ext = [n for n in names if n.startswith("_core.") and n.endswith(".so")]
    assert len(ext) == 1 and Path(_core.__file__).name == ext[0]
    # Stubs beside the extension module, so that type checkers prefer them to the binary.
    assert Path(_core.__file__).parent == STUBS.parent
    # The Python files carry annotations (inline types, PEP 561), e.g. the reader's entry point.
    assert inspect.signature(fvpm.open_run).return_annotation in ("Run", fvpm.Run)


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="Debian's mypy (python3-mypy) not installed")
def test_mypy_accepts_the_package_and_a_user_and_rejects_a_wrong_use(tmp_path):
    (tmp_path / "user.py").write_text(textwrap.dedent("""\
        import fvpm
        sim: fvpm.Simulation = fvpm.Simulation("case.toml", overrides=["discretisation.nx=8"])
        ok, reason = sim.step(0.1)
        total: float = float(sim.position.sum())
        with fvpm.open_run("run.h5") as run:
            p = run.snapshot(-1)["pressure"]
            t: float = run.snapshot(0).time
            n: int = len(run)
            s = run.series["time"]
        status: int = fvpm.run("case.toml", out="x.h5")
        """))
    # The stubs are used, not Any: a wrong argument type and a misspelt property are errors.
    (tmp_path / "wrong.py").write_text("import fvpm\nfvpm.Simulation(3)\nfvpm.open_run('r.h5').snapshot(0).tiem\n")
    env = {"MYPYPATH": str(PACKAGE_DIR.parent), "PATH": "/usr/bin:/bin"}
    # One run (about 4 s) under --strict: the user and the wrong use, and the package they import
    # (followed imports are checked too; h5py, without stubs, is the one ignored import).
    r = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", "--cache-dir=/dev/null",
                        "user.py", "wrong.py"], capture_output=True, text=True, env=env, cwd=tmp_path)
    errors = sorted({line.split(": error")[0] for line in r.stdout.splitlines() if ": error" in line})
    assert errors == ["wrong.py:2", "wrong.py:3"], r.stdout + r.stderr
