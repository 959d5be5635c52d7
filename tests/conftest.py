"""Shared fixtures: coarse runs of the default scenes, made once per test session."""
from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent

# CI-sized meshes: graded like the defaults, about 1k P2 cells per half pile
COARSE = ["mesh.size=0.08", "mesh.apex_size=0.02", "mesh.surface_size=0.04"]


class Run:
    """A finished run folder: its summary and quadrature-point data."""

    def __init__(self, folder: pathlib.Path):
        self.folder = folder
        self.summary = json.loads((folder / "summary.json").read_text())
        self.qp = dict(np.load(folder / "stress_qp.npz")) if (folder / "stress_qp.npz").exists() else None


@pytest.fixture(scope="session")
def run_scene_coarse(tmp_path_factory):
    """run_scene_coarse(scene, *overrides) -> Run, cached per argument list."""
    from model.runs.run import run_scene
    from model.scenes.load import load_scene

    cache = {}

    def run(scene_name, *overrides, coarse=True):
        key = (scene_name, overrides, coarse)
        if key not in cache:
            scene = load_scene(scene_name, (COARSE if coarse else []) + list(overrides))
            folder = tmp_path_factory.mktemp(scene_name)
            run_scene(scene, folder / "out")
            cache[key] = Run(folder / "out")
        return cache[key]

    return run
