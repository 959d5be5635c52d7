"""The QUICK switch of the book: ``make report QUICK=1`` sets ``SANDPILE_QUICK=1``, and
every FE run then uses the coarse meshes :data:`QUICK_MESH`; the runs of chapter 7 (which
may stop) get fewer step halvings (:data:`HARD`, :data:`QUICK_HARD`)."""
from __future__ import annotations

from model.core import switches


QUICK_ENV = switches.QUICK_ENV
#: mesh overrides of QUICK builds: graded like the scene defaults (0.03 / 0.005 / 0.015),
#: about a quarter of the cells (1.7k below repose, 1.1k at repose)
QUICK_MESH = ("mesh.size=0.06", "mesh.apex_size=0.01", "mesh.surface_size=0.03")


def quick() -> bool:
    """True for a QUICK build (``SANDPILE_QUICK=1``, set by ``make report QUICK=1``;
    ``model.core.switches``)."""
    return switches.quick()


#: the runs of chapter 7 (which may stop) get fewer step halvings than the scenes' 6, so
#: that a run that does not converge stops within minutes: each failed attempt goes
#: through the solver's whole viscoplastic continuation (hundreds of Newton iterations)
HARD = ("solver.max_step_cuts=2",)
QUICK_HARD = ("solver.max_step_cuts=1",)
HARD_CHAPTER = "07"


def mode_text() -> str:
    if quick():
        return ("QUICK build (`make report QUICK=1`): every FE run of this page uses the coarse "
                f"meshes `{' '.join(QUICK_MESH)}`, and the runs of chapter 7 `{' '.join(QUICK_HARD)}`; "
                "the numbers are those of the coarse meshes.")
    return ("Full build (`make report`): every FE run uses the mesh sizes of its scene file; the runs "
            f"of chapter 7 use `{' '.join(HARD)}`.")


def mode_note():
    """A note for the top of a page saying which build this is."""
    from IPython.display import Markdown
    return Markdown(f"```{{note}}\n{mode_text()}\n```")
