"""Scene results cached by scene content plus code version.

``cached_run(scene_name, overrides)`` returns the folder of a finished run of the
resolved scene, running it only when no run with the same key exists. The key is the
sha256 of the resolved scene (every parameter, defaults included, not the file name it
came from) and of the source of the model and the meshes (``code_version``), so a
changed parameter or a changed line of model code gives a new run, while a prose edit in
the book reuses every run. Runs live in ``results/cache/<key>/`` (git-ignored); a run is
complete exactly when its folder exists, since ``run_scene`` renames it into place.
"""
from __future__ import annotations

import functools
import hashlib
import json
import pathlib

from .run import REPO_ROOT, run_scene
from .scene import load_scene

CACHE_DIR = REPO_ROOT / "results" / "cache"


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


def scene_key(scene: dict) -> str:
    content = {k: v for k, v in scene.items() if k not in ("source",)}
    payload = json.dumps(content, sort_keys=True) + code_version()
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


def cached_run(scene_name: str, overrides=(), log=None) -> pathlib.Path:
    """Folder of a finished run of ``scene_name`` with ``overrides`` (run if needed)."""
    return cached_scene_run(load_scene(scene_name, list(overrides)), log=log)


def cached_scene_run(scene: dict, log=None) -> pathlib.Path:
    """Folder of a finished run of a resolved scene (run if needed)."""
    folder = CACHE_DIR / f"{scene['name']}-{scene_key(scene)}"
    if not (folder / "summary.json").exists():
        run_scene(scene, folder, log=log)
    return folder
