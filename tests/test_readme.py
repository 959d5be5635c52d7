"""Every command of the README's code blocks runs as the README says (issue: what a user
types works).

The shell lines of every fenced ``sh`` block (``make`` lines excepted: CI runs ``make test``
and ``make report`` itself) run in order, in one temporary working folder with its own
caches, each with bash; the ``python`` blocks run with the venv's interpreter there. The
only thing the test changes is the documented mesh switch ``SANDPILE_MESH_SCALE`` (every
mesh size doubled, ``model.api.MESH_SCALE_ENV``), never a command. A line whose comment
begins with ``stops:`` must exit 1 with exactly one ``error:`` line; every other line exits
0. No line may print a traceback.
"""
from __future__ import annotations

import os
import pathlib
import re
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
README = REPO / "README.md"
#: the test's one change to what a user would run: coarser meshes (model.api.MESH_SCALE_ENV)
MESH_SCALE = "2"
FENCE = re.compile(r"^```(\w+)\s*\n(.*?)^```\s*$", re.S | re.M)


def readme_blocks(text: str) -> list[tuple[str, str]]:
    """(language, body) of every fenced code block."""
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(text)]


def shell_lines(text: str) -> list[str]:
    """The command lines of the ``sh`` blocks, in order: blank lines, comments and ``make``
    lines left out."""
    lines = []
    for language, body in readme_blocks(text):
        if language != "sh":
            continue
        for line in body.splitlines():
            stripped = line.strip()
            if stripped and not stripped.startswith("#") and not stripped.startswith("make "):
                lines.append(stripped)
    return lines


def python_blocks(text: str) -> list[str]:
    return [body for language, body in readme_blocks(text) if language == "python"]


def expected_exit(line: str) -> int:
    """1 for a line marked ``# stops: ...``, else 0."""
    return 1 if re.search(r"#\s*stops:", line) else 0


def test_the_readme_commands_are_found():
    """The extraction is not vacuous: the run, pour, experiment, point and Python examples."""
    lines = shell_lines(README.read_text())
    assert sum(".venv/bin/sandpile run" in line or "-m model run" in line for line in lines) >= 8
    assert any("construction.mode=layers" in line and "construction" in line.split("effects=")[1] for line in lines
               if "effects=" in line)
    assert any(expected_exit(line) == 1 for line in lines)
    assert any("-m model point" in line for line in lines)
    assert python_blocks(README.read_text())


def test_the_extraction_reads_blocks_and_marks(tmp_path):
    text = ("x\n```sh\nmake test\n.venv/bin/sandpile scenes   # list\n# a comment\n\n"
            ".venv/bin/sandpile run a   # stops: why\n```\n```python\nprint(1)\n```\n```text\nnot run\n```\n")
    assert shell_lines(text) == [".venv/bin/sandpile scenes   # list", ".venv/bin/sandpile run a   # stops: why"]
    assert [expected_exit(line) for line in shell_lines(text)] == [0, 1]
    assert python_blocks(text) == ["print(1)\n"]


@pytest.fixture(scope="module")
def user_folder(tmp_path_factory):
    """One working folder for the README's lines, in order (a later line may read what an
    earlier one wrote, as a user's shell would), with its own caches."""
    folder = tmp_path_factory.mktemp("readme")
    (folder / ".venv").symlink_to(REPO / ".venv")
    env = {**os.environ, "SANDPILE_CACHE_DIR": str(folder / "cache"), "SANDPILE_MESH_SCALE": MESH_SCALE,
           "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"}
    for name in ("SANDPILE_RUN_CACHE", "SANDPILE_MESH_CACHE", "SANDPILE_STATE_DIR", "SANDPILE_QUICK"):
        env.pop(name, None)
    return folder, env


def _check(result, expected: int, what: str) -> None:
    assert "Traceback" not in result.stderr + result.stdout, f"{what}: a traceback\n{result.stderr[-3000:]}"
    assert result.returncode == expected, (f"{what}: exit {result.returncode}, expected {expected}\n"
                                           f"{result.stderr[-3000:]}")
    if expected == 1:
        errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
        assert len(errors) == 1, f"{what}: expected one error: line, got {errors}"


@pytest.mark.parametrize("line", shell_lines(README.read_text()))
def test_readme_shell_line(line, user_folder):
    folder, env = user_folder
    result = subprocess.run(["bash", "-c", line], cwd=folder, env=env, capture_output=True, text=True,
                            timeout=900)
    _check(result, expected_exit(line), line)


@pytest.mark.parametrize("index", range(len(python_blocks(README.read_text()))))
def test_readme_python_block(index, user_folder):
    folder, env = user_folder
    script = folder / f"readme_block_{index}.py"
    script.write_text(python_blocks(README.read_text())[index])
    result = subprocess.run([str(REPO / ".venv/bin/python"), script.name], cwd=folder, env=env,
                            capture_output=True, text=True, timeout=900)
    _check(result, 0, f"python block {index}")


def api_example(doc: str) -> str:
    """The indented code block after ``Example ...::`` in a docstring."""
    lines = doc.split("::\n", 1)[1].splitlines()
    body = []
    for line in lines[1:] if not lines[0].strip() else lines:
        if line.strip() and not line.startswith("    "):
            break
        body.append(line[4:])
    return "\n".join(body).strip() + "\n"


def test_the_api_docstring_example_runs(user_folder):
    """model.api's docstring example (the entry point's documentation) runs as written."""
    import model.api
    folder, env = user_folder
    example = api_example(model.api.__doc__)
    assert example.startswith("from model import run\n")
    script = folder / "api_docstring_example.py"
    script.write_text(example)
    result = subprocess.run([str(REPO / ".venv/bin/python"), script.name], cwd=folder, env=env,
                            capture_output=True, text=True, timeout=900)
    _check(result, 0, "model.api docstring example")
    assert result.stdout.split()[0] == "True"
