"""Chapter 8, the paper's experiments: the study sizes of each build mode (the studies
run through ``model.runs.experiments`` and the results cache)."""
from __future__ import annotations

from .mode import QUICK_MESH, quick


#: chapter 8, the paper's experiments: (study, settings) per build mode; each study runs
#: through model.runs.experiments / model.runs.cache (cached by scene content + code version)
EXPERIMENTS = {
    "full": {"segments": 20, "piles": 8, "depths": (0.02, 0.04, 0.06, 0.1, 0.15), "levels": (0, 1, 2)},
    "quick": {"segments": 10, "piles": 4, "depths": (0.02, 0.05, 0.1), "levels": (0,)},
}


def experiment_settings() -> dict:
    """The chapter-7 study sizes of this build, plus the mesh overrides of its runs."""
    settings = dict(EXPERIMENTS["quick" if quick() else "full"])
    settings["mesh"] = list(QUICK_MESH) if quick() else []
    return settings
