"""Every code block of README.md and docs/*.md runs, verbatim, under the suite.

Each document's blocks run in the order they appear, in one fresh temporary working
directory per document (so a block may read what an earlier block of the same page
wrote, as a reader following the page would):

* ```` ```python ````: the block, saved as a script, runs in a fresh interpreter (this one,
  ``sys.executable``), so ``__name__ == "__main__"`` as for a reader's script; it must exit 0.
* ```` ```bash ````: each command (continuation lines joined, ``&&`` splitting one line into
  several) is handled by what it is:

  - ``auvsim ...`` and ``python -m auvsim ...`` run with this interpreter and must exit 0;
  - ``python -m pip install [-q] -e .`` or ``-e ".[extra,...]"`` is checked, not run: the
    extras must exist in pyproject.toml (the suite runs in an environment where the package is
    installed already, and must not change it);
  - ``python -m pytest -q`` is checked, not run: it is this suite, the README's test command;
  - anything else fails the test: a new kind of command needs a rule here.
* ```` ```toml ````: parsed with tomllib, written to a file and loaded with auvsim's loader: a
  vehicle (it has ``[rigid_body]``) with ``load_vehicle``, a scenario with a ``[sweep]`` table
  with ``auvsim.sweep.load_study``, any other with ``load_scenario``.
* ```` ```text ````: output or notation shown to the reader, not run.  A block with no language,
  or another one, fails: nothing is skipped without saying so.
"""

from __future__ import annotations

import os
import importlib
import re
import shlex
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN = ("python", "bash", "toml")
SHOWN = ("text",)
#: The README's test command (what CI runs, see .ci/run): checked, never run from inside the suite.
TEST_COMMAND = ["python", "-m", "pytest", "-q"]
#: The README's two quick-start commands, which must stay true word for word (tests/README.md).
QUICK_START = (
    'python -m pip install -e . && python -m auvsim simulate paper-circle-2d --out results',
    'python -m pip install -q -e ".[test]" && python -m pytest -q',
)
#: A guard against a block that hangs (not a timing requirement: the blocks take seconds).
HANG_GUARD = 600

_FENCE = re.compile(r"^```(?P<lang>[^`\n]*)\n(?P<body>.*?)^```[ \t]*$", re.M | re.S)


@dataclass(frozen=True)
class Block:
    path: Path
    line: int
    lang: str
    body: str

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def blocks(path: Path) -> list[Block]:
    """The fenced code blocks of a Markdown file, with the line number of their opening fence."""
    text = path.read_text(encoding="utf-8")
    return [Block(path, text.count("\n", 0, m.start()) + 1, m["lang"].strip(), m["body"])
            for m in _FENCE.finditer(text)]


def _ids(paths):
    return [str(p.relative_to(ROOT)) for p in paths]


def _extras() -> set[str]:
    return set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])


def commands(block: Block) -> list[list[str]]:
    """The commands of a bash block as argument lists: continuations joined, comments dropped, split at &&."""
    out = []
    for line in block.body.replace("\\\n", " ").splitlines():
        argv = shlex.split(line, comments=True)
        while argv:
            cut = argv.index("&&") if "&&" in argv else len(argv)
            out.append(argv[:cut])
            argv = argv[cut + 1:]
    return [c for c in out if c]


def check_install(argv: list[str], where: str) -> None:
    """``python -m pip install [-q] -e SPEC`` with SPEC ``.`` or ``.[extras]`` of this project."""
    options = argv[4:]
    if options[:1] == ["-q"]:
        options = options[1:]
    assert len(options) == 2 and options[0] == "-e", f"{where}: unexpected install command {shlex.join(argv)}"
    match = re.fullmatch(r"\.(?:\[(?P<extras>[\w,-]+)\])?", options[1])
    assert match, f"{where}: installs {options[1]!r}, not this project (. or .[extras])"
    unknown = set((match["extras"] or "").split(",")) - {""} - _extras()
    assert not unknown, f"{where}: no such extra in pyproject.toml: {sorted(unknown)}"


def _environment() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg"}


def _run(argv: list[str], cwd: Path, where: str) -> None:
    proc = subprocess.run(argv, cwd=cwd, env=_environment(), capture_output=True, text=True, timeout=HANG_GUARD)
    assert proc.returncode == 0, (f"{where}: {shlex.join(argv)} exited {proc.returncode}\n"
                                  f"stdout:\n{proc.stdout[-3000:]}\nstderr:\n{proc.stderr[-3000:]}")


def run_bash(block: Block, cwd: Path) -> None:
    for argv in commands(block):
        if argv[:4] == ["python", "-m", "pip", "install"]:
            check_install(argv, block.where)
        elif argv[:3] == ["python", "-m", "pytest"]:
            assert argv == TEST_COMMAND, f"{block.where}: the test command is {shlex.join(TEST_COMMAND)}"
        elif argv[:1] == ["auvsim"] or argv[:3] == ["python", "-m", "auvsim"]:
            rest = argv[1:] if argv[0] == "auvsim" else argv[3:]
            _run([sys.executable, "-m", "auvsim", *rest], cwd, block.where)
        else:
            pytest.fail(f"{block.where}: {shlex.join(argv)!r} is not a command this test knows how to run "
                        "(add a rule to tests/test_docs.py, or mark the block ```text if it is not to be run)")


def run_python(block: Block, cwd: Path, scripts: Path) -> None:
    script = scripts / f"{block.path.stem}-{block.line}.py"
    script.write_text(block.body, encoding="utf-8")
    _run([sys.executable, str(script)], cwd, block.where)


def load_toml(block: Block, cwd: Path) -> None:
    from auvsim import load_scenario, load_vehicle, load_vehicle6

    data = tomllib.loads(block.body)
    path = cwd / f"{block.path.stem}-{block.line}.toml"
    path.write_text(block.body, encoding="utf-8")
    if data.get("dof") == 6 and "rigid_body" in data:
        load_vehicle6(path)
    elif data.get("dof") == 6:
        from auvsim.simulation.scenario6 import load_scenario6

        load_scenario6(path)
    elif "rigid_body" in data:
        load_vehicle(path)
    elif "sweep" in data:
        from auvsim.sweep import load_study

        load_study(str(path))
    else:
        load_scenario(path)


RUNNABLE = [p for p in DOCUMENTS if any(b.lang in RUN for b in blocks(p))]


@pytest.mark.parametrize("path", DOCUMENTS, ids=_ids(DOCUMENTS))
def test_every_block_says_whether_it_runs(path):
    for block in blocks(path):
        assert block.lang in RUN + SHOWN, (
            f"{block.where}: a ```{block.lang} block; give it one of the languages {', '.join(RUN)} "
            "(run by tests/test_docs.py) or ```text (shown, not run)")


@pytest.mark.parametrize("path", RUNNABLE, ids=_ids(RUNNABLE))
def test_the_blocks_of_each_document_run(path, tmp_path):
    cwd, scripts = tmp_path / "work", tmp_path / "scripts"
    cwd.mkdir()
    scripts.mkdir()
    for block in blocks(path):
        if block.lang == "python":
            run_python(block, cwd, scripts)
        elif block.lang == "bash":
            run_bash(block, cwd)
        elif block.lang == "toml":
            load_toml(block, cwd)


#: A test cited in a document, as `tests/test_x.py::test_name` (docs/reliability.md cites one per promise).
_CITED = re.compile(r"`(tests/test_\w+\.py)::(test_\w+)`")


@pytest.mark.parametrize("path", DOCUMENTS, ids=_ids(DOCUMENTS))
def test_every_test_a_document_cites_exists(path):
    for file, name in _CITED.findall(path.read_text(encoding="utf-8")):
        source = ROOT / file
        assert source.is_file(), f"{path.relative_to(ROOT)} cites {file}, which does not exist"
        assert re.search(rf"^def {name}\(", source.read_text(encoding="utf-8"), re.M), (
            f"{path.relative_to(ROOT)} cites {file}::{name}, which is not a test there")


#: A dotted name of auvsim in a document's code span: `auvsim.simulation.limits.MAX_STEPS`, `auvsim.simulate(...)`.
_NAMED = re.compile(r"`(auvsim(?:\.\w+)+)")
#: Dotted strings that are not Python names: the Parquet metadata key of a study's fingerprint.
_NOT_NAMES = {"auvsim.sweep.fingerprint"}


def _resolves(dotted: str) -> bool:
    """True when ``dotted`` is a module of auvsim or an attribute reached from one."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


@pytest.mark.parametrize("path", DOCUMENTS, ids=_ids(DOCUMENTS))
def test_every_auvsim_name_a_document_gives_exists(path):
    """Moving a module or renaming a function cannot leave a document pointing at nothing."""
    missing = sorted({n for n in _NAMED.findall(path.read_text(encoding="utf-8")) if n not in _NOT_NAMES and not _resolves(n)})
    assert not missing, f"{path.relative_to(ROOT)} names what auvsim does not have: {missing}"


#: A row of docs/reliability.md's table of bounds: `NAME`[, `NAME`] | value | `module` | ...
_BOUND_ROW = re.compile(r"^\| `([A-Z_]+)`(?:, `([A-Z_]+)`)? \|[^|]*\| `(auvsim[\w.]*)` \|", re.M)


def test_every_bound_of_the_reliability_page_is_where_it_says():
    rows = _BOUND_ROW.findall((ROOT / "docs" / "reliability.md").read_text(encoding="utf-8"))
    assert len(rows) >= 15
    missing = [f"{module}.{name}" for *names, module in rows for name in names
               if name and not hasattr(importlib.import_module(module), name)]
    assert not missing, f"docs/reliability.md places bounds where they are not: {missing}"


def test_the_readme_quick_start_commands_are_the_ci_commands():
    readme = [b.body.strip() for b in blocks(ROOT / "README.md") if b.lang == "bash"]
    ci = (ROOT / ".ci" / "run").read_text()
    for command in QUICK_START:
        assert command in readme, f"README.md lost its quick-start command {command!r}"
        assert re.search(rf"^{re.escape(command)}$", ci, re.M), f".ci/run does not run {command!r}"


def test_the_fence_parser_and_the_command_rules():
    page = ROOT / "tests" / "data" / "fences.md"
    found = blocks(page)
    assert [(b.line, b.lang) for b in found] == [(3, "bash"), (9, ""), (13, "text")]
    assert commands(found[0]) == [["python", "-m", "pip", "install", "-e", ".[dask]"],
                                  ["auvsim", "sweep", "paper-circle-2d", "--samples", "3"],
                                  ["auvsim", "scenarios"]]
    check_install(["python", "-m", "pip", "install", "-q", "-e", ".[test]"], "x")
    with pytest.raises(AssertionError, match=r"no such extra in pyproject.toml: \['tset'\]"):
        check_install(["python", "-m", "pip", "install", "-e", ".[tset]"], "x")
    with pytest.raises(AssertionError, match="not this project"):
        check_install(["python", "-m", "pip", "install", "-e", "numpy"], "x")
    with pytest.raises(pytest.fail.Exception, match="'rm -rf results' is not a command"):
        run_bash(Block(page, 1, "bash", "rm -rf results\n"), ROOT)
    with pytest.raises(AssertionError, match="the test command is python -m pytest -q"):
        run_bash(Block(page, 1, "bash", "python -m pytest -x\n"), ROOT)
