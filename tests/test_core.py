"""model.core: the code version hashes code, not docstrings or comments; the atomic
writer leaves either the old or the new content, never a partial one; the JSON cleaner."""
import json
import math
import pathlib
import shutil

import numpy as np
import pytest

from model.core import io
from model.core.provenance import code_version, source_digest

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture
def source_copy(tmp_path):
    """A temporary copy of model/ and meshes/ (no caches)."""
    for folder in ("model", "meshes"):
        shutil.copytree(REPO / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__", "cache"))
    return tmp_path


def _edit(path: pathlib.Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) >= 1, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1))


def test_code_version_is_the_digest_of_this_tree():
    assert code_version() == source_digest(REPO)


def test_docstring_and_comment_edits_keep_the_code_version(source_copy):
    before = source_digest(source_copy)
    material = source_copy / "model" / "constitutive" / "material.py"
    text = material.read_text()
    # a module docstring, a function docstring and a comment, all edited
    first_doc = text.index('"""') + 3
    material.write_text(text[:first_doc] + "Edited prose. " + text[first_doc:])
    _edit(material, "\ndef ", "\n# a new comment line\ndef ")
    schema = source_copy / "model" / "scenes" / "schema.py"
    _edit(schema, '    """', '    """A reworded docstring.\n\n    ')
    assert source_digest(source_copy) == before


@pytest.mark.parametrize("edit", ["constant", "statement", "scene file", "new module"])
def test_code_edits_change_the_code_version(source_copy, edit):
    before = source_digest(source_copy)
    if edit == "constant":
        _edit(source_copy / "model" / "analysis" / "wedge_analysis.py", "0.5", "0.50001")
    elif edit == "statement":
        _edit(source_copy / "meshes" / "pile.py", "\ndef ", "\nUNUSED_NAME = None\n\n\ndef ")
    elif edit == "scene file":
        _edit(source_copy / "model" / "scenes" / "below-repose.toml", "[", "# a comment in a data file\n[")
    else:
        (source_copy / "model" / "core" / "extra.py").write_text("X = 1\n")
    assert source_digest(source_copy) != before


def test_atomic_file_write_replaces_whole_or_not_at_all(tmp_path):
    target = tmp_path / "sub" / "result.json"
    io.write_json(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1}
    with pytest.raises(RuntimeError):
        with io.atomic_path(target) as tmp:
            tmp.write_text('{"a": 2, "partial')
            raise RuntimeError("the writer fails half way")
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in target.parent.iterdir()) == ["result.json"]


def test_atomic_path_keeps_the_suffix_for_format_choosing_writers(tmp_path):
    target = tmp_path / "state.npz"
    with io.atomic_path(target) as tmp:
        assert tmp.suffix == ".npz" and tmp.parent == tmp_path and tmp.name.startswith(".")
        np.savez(tmp, u=np.arange(3.0))    # np.savez appends .npz to any other name
    with np.load(target) as data:
        assert data["u"].tolist() == [0.0, 1.0, 2.0]
    assert [p.name for p in tmp_path.iterdir()] == ["state.npz"]


def test_atomic_folder_replaces_an_existing_folder(tmp_path):
    target = tmp_path / "run"
    for content in ("old", "new"):
        with io.atomic_path(target, folder=True) as tmp:
            (tmp / "summary.json").write_text(content)
            if content == "new":
                assert (target / "summary.json").read_text() == "old"   # untouched until the end
    assert (target / "summary.json").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_json_ready():
    data = {"nan": float("nan"), "inf": np.float64(np.inf), "flag": np.bool_(True), "true": True,
            "n": np.int64(3), "x": np.float32(0.5), "array": np.array([[1, 2]]), "tuple": (1.0, None),
            "path": pathlib.PurePosixPath("a/b"), 7: "int key"}
    out = io.json_ready(data)
    assert out == {"nan": None, "inf": None, "flag": True, "true": True, "n": 3, "x": 0.5,
                   "array": [[1, 2]], "tuple": [1.0, None], "path": "a/b", "7": "int key"}
    assert out["true"] is True and out["flag"] is True     # booleans are not turned into 1
    assert type(out["n"]) is int and type(out["x"]) is float
    assert json.loads(io.json_text(data)) == out
    assert "NaN" not in io.json_text({"x": math.nan})
