"""Scene results cached by scene content plus code version.

``cached_run(scene_name, overrides)`` returns the folder of a finished run of the
resolved scene, running it only when no run with the same key exists. The key is the
sha256 of the resolved scene (every parameter, defaults included, not the file name it
came from) and of the source of the model and the meshes (``code_version``), so a
changed parameter or a changed line of model code gives a new run, while a prose edit in
the book reuses every run. Runs live in ``<run cache>/<scene>-<key>/``; a run is complete
exactly when its folder exists, since ``run_scene`` renames it into place.

Where the run cache is (:func:`run_cache_dir`): ``$SANDPILE_RUN_CACHE`` when set, else
``$SANDPILE_CACHE_DIR/runs``, else ``$XDG_CACHE_HOME/sandpile/runs`` (``~/.cache`` when
XDG_CACHE_HOME is unset); never inside the installed package. The book sets
``SANDPILE_RUN_CACHE=<repo>/results/cache`` (``book/rh/__init__.py``, the Makefile).
"""
from __future__ import annotations

import functools
import hashlib
import json
import pathlib
import subprocess

from meshes.pile import user_cache_dir

from model.scenes.schema import load_scene

#: the folder holding the model/ and meshes/ packages (the repository, or site-packages)
REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]

#: environment variable naming the run cache folder
RUN_CACHE_ENV = "SANDPILE_RUN_CACHE"


def run_cache_dir() -> pathlib.Path:
    """The folder of cached runs (read at every call; see the module docstring)."""
    return user_cache_dir("runs", RUN_CACHE_ENV)


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of every Python source and scene file of the model and the mesh generator."""
    digest = hashlib.sha256()
    for folder in ("model", "meshes"):
        for path in sorted((REPO_ROOT / folder).rglob("*")):
            if path.suffix in (".py", ".toml") and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(REPO_ROOT)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def git_commit() -> dict:
    """The git commit of the source tree, when it is a git checkout:
    {"commit": sha, "dirty": bool} or {"commit": None, "why": ...} (an installed copy)."""
    if not (REPO_ROOT / ".git").exists():
        return {"commit": None, "why": f"{REPO_ROOT} is not a git checkout (an installed copy)"}
    try:
        sha = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--", "model", "meshes"],
                                capture_output=True, text=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        return {"commit": None, "why": f"git failed ({exc.__class__.__name__})"}
    return {"commit": sha, "dirty": bool(status.strip())}


def provenance() -> dict:
    """What code computed a run: ``source_hash`` (:func:`code_version`, the hash the
    caches use) and the git commit with whether model/ or meshes/ had uncommitted edits."""
    return {"source_hash": code_version(), "git": git_commit(), "package_version": package_version()}


def package_version() -> str:
    """The installed distribution's version (pyproject), or the source tree's."""
    from importlib import metadata
    try:
        return metadata.version("sandpile-wedge")
    except metadata.PackageNotFoundError:
        import tomllib
        return tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]["version"]


def scene_key(scene: dict) -> str:
    content = {k: v for k, v in scene.items() if k not in ("source",)}
    payload = json.dumps(content, sort_keys=True) + code_version()
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


def cached_run(scene_name: str, overrides=(), log=None) -> pathlib.Path:
    """Folder of a finished run of ``scene_name`` with ``overrides`` (run if needed)."""
    return cached_scene_run(load_scene(scene_name, list(overrides)), log=log, overrides=overrides)


def cached_scene_run(scene: dict, log=None, overrides=()) -> pathlib.Path:
    """Folder of a finished run of a resolved scene (run if needed); ``overrides`` are
    recorded in its summary (the key is the resolved scene's)."""
    folder = run_cache_dir() / f"{scene['name']}-{scene_key(scene)}"
    if not (folder / "summary.json").exists():
        from model.runs.run import run_scene   # (dolfinx is imported only when a run is needed)
        run_scene(scene, folder, log=log, overrides=overrides)
    return folder
