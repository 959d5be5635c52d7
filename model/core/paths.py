"""Where the project's files are: the source tree and the caches.

* :data:`REPO_ROOT`: the folder holding the ``model`` and ``meshes`` packages (the
  repository, or site-packages for an installed copy).
* The caches (generated meshes, cached runs, stored gravity states) are never written
  into the installed package. One rule places each of them (:func:`user_cache_dir`):
  ``$<its own variable>`` when set (``SANDPILE_MESH_CACHE``, ``SANDPILE_RUN_CACHE``,
  ``SANDPILE_STATE_DIR``); else ``$SANDPILE_CACHE_DIR/<kind>``; else
  ``$XDG_CACHE_HOME/sandpile/<kind>`` (``XDG_CACHE_HOME`` defaults to ``~/.cache``).
  The environment is read at every call (a test or the book may change it).

This module imports nothing of the project.
"""
from __future__ import annotations

import os
import pathlib

#: the folder holding the model/ and meshes/ packages (the repository, or site-packages)
REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]

#: root of every cache of the project (meshes, runs, stored states)
CACHE_ROOT_ENV = "SANDPILE_CACHE_DIR"
#: the mesh cache alone
MESH_CACHE_ENV = "SANDPILE_MESH_CACHE"
#: the run cache alone
RUN_CACHE_ENV = "SANDPILE_RUN_CACHE"
#: the stored gravity states alone
STATE_DIR_ENV = "SANDPILE_STATE_DIR"


def user_cache_dir(kind: str, env: str | None = None) -> pathlib.Path:
    """The folder of one cache (``kind`` = meshes, runs, states): ``$<env>`` when set;
    else ``$SANDPILE_CACHE_DIR/<kind>``; else ``$XDG_CACHE_HOME/sandpile/<kind>``
    (``XDG_CACHE_HOME`` defaults to ``~/.cache``). Never inside the installed package."""
    if env and os.environ.get(env):
        return pathlib.Path(os.environ[env])
    if os.environ.get(CACHE_ROOT_ENV):
        return pathlib.Path(os.environ[CACHE_ROOT_ENV]) / kind
    xdg = os.environ.get("XDG_CACHE_HOME") or str(pathlib.Path.home() / ".cache")
    return pathlib.Path(xdg) / "sandpile" / kind


def mesh_cache_dir() -> pathlib.Path:
    """The folder of generated meshes (``SANDPILE_MESH_CACHE``, or the rule above)."""
    return user_cache_dir("meshes", MESH_CACHE_ENV)


def run_cache_dir() -> pathlib.Path:
    """The folder of cached runs (``SANDPILE_RUN_CACHE``, or the rule above)."""
    return user_cache_dir("runs", RUN_CACHE_ENV)


def state_dir() -> pathlib.Path:
    """The folder of stored gravity states (``SANDPILE_STATE_DIR``, or the rule above)."""
    return user_cache_dir("states", STATE_DIR_ENV)
