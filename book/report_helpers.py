"""Shared helpers of the book's pages (the only Python module of the book).

The pages call the model (``model.runs.cache.cached_run``, ``model.runs.verification``,
``model.analysis.wedge_theory``, ``model.analysis.wedge_analysis``, ...) and never re-implement it; this
module holds what several pages share and what is not physics:

* the QUICK switch (:func:`quick`, environment variable ``SANDPILE_QUICK``): coarse meshes
  for ``make report QUICK=1``;
* the registry of every FE run the book uses (:data:`BOOK_RUNS`), and :func:`run`, which
  refuses a run that is not registered, so that the reproducibility page can list them all;
* captions (:func:`params_text`), and :func:`glue_figure` to hand a figure to a MyST
  ``{glue:figure}`` directive;
* pyvista off-screen renders of a run on its mesh (:func:`pile_grid`, :func:`render_fields`,
  :func:`render_plastic_zone`);
* matplotlib plots of a run's summary and quadrature data (Newton histories, base pressure,
  self-similarity profiles);
* the build-time record of ``make report`` (``python book/report_helpers.py record-build``).

Sign conventions. The model computes in the FE frame (x horizontal, axis at x = 0, y up,
base y = 0), **tension positive**. Every stress this module draws is converted to the
paper's convention by :func:`model.analysis.wedge_theory.fe_to_paper`: r = |x| outward, z = H - y
down from the apex, **compression positive**, divided by rho g H (so dimensionless).
Lengths are in units of the pile height H.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import platform
import sys
import time

import numpy as np

BOOK_DIR = pathlib.Path(__file__).resolve().parent
REPO = BOOK_DIR.parent
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
# the book's caches live in the repository, where `make clean` and the reproducibility
# page expect them (the model's defaults are the user cache, model/runs/cache.py)
os.environ.setdefault("SANDPILE_RUN_CACHE", str(REPO / "results" / "cache"))
os.environ.setdefault("SANDPILE_STATE_DIR", str(REPO / "results" / "states"))
os.environ.setdefault("SANDPILE_MESH_CACHE", str(REPO / "meshes" / "cache"))

# VTK must be loaded before dolfinx: with dolfinx's C++ libraries loaded first, VTK's
# scalar bars abort the kernel (std::bad_alloc in std::regex inside vtk::is_printf_format;
# the VTK wheel and Debian's libraries instantiate the same std::regex templates with
# different C++ ABIs). Import this module before anything that imports dolfinx.
# (Run as a script, for the build record of `make report`, it imports neither.)
# pooch (under pyvista) imports tqdm.auto, which in a kernel without ipywidgets warns that
# its notebook widget is missing; the book draws no progress bars
import warnings  # noqa: E402
warnings.filterwarnings("ignore", message="IProgress not found")

if __name__ != "__main__":
    if "dolfinx" in sys.modules and "vtkmodules.vtkRenderingAnnotation" not in sys.modules:
        raise ImportError("import report_helpers before dolfinx (model.runs.run, model.runs.verification, ...): "
                          "VTK's annotation library must be loaded first")
    import vtk  # noqa: F401  (all VTK modules, before dolfinx)

    from model.analysis import wedge_theory as wt
    from model.runs.cache import cached_run

# ------------------------------------------------------------------ the QUICK switch
QUICK_ENV = "SANDPILE_QUICK"
#: mesh overrides of QUICK builds: graded like the scene defaults (0.03 / 0.005 / 0.015),
#: about a quarter of the cells (1.7k below repose, 1.1k at repose)
QUICK_MESH = ("mesh.size=0.06", "mesh.apex_size=0.01", "mesh.surface_size=0.03")


def quick() -> bool:
    """True for a QUICK build (``SANDPILE_QUICK=1``, set by ``make report QUICK=1``)."""
    return os.environ.get(QUICK_ENV, "0").strip().lower() in ("1", "true", "yes", "on")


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


# ------------------------------------------------------------------ the book's runs
SWEEP_SLOPES = (10.0, 15.0, 20.0, 25.0, 28.0, 30.0)


def _sweep_run(slope):
    if slope == 20.0:
        return ("below-repose", ())
    if slope == 30.0:
        return ("at-repose", ())
    return ("below-repose", (f"geometry.slope_deg={slope:g}",))


def sweep():
    """[(slope, scene, overrides)] of the slope sweep of chapter 5 (phi = 30 deg)."""
    return [(s, *_sweep_run(s)) for s in SWEEP_SLOPES]


#: the mesh refinement of chapter 5: apex and surface sizes halved (applied after the
#: QUICK meshes in a QUICK build, so it is a refinement of whichever mesh is in use)
REFINED = ("mesh.apex_size=0.0025", "mesh.surface_size=0.0075")

#: every FE run of the book: (chapter, scene, overrides); QUICK adds QUICK_MESH in front
BOOK_RUNS = [
    ("02, 03, 04, 05", "below-repose", ()),
    ("02, 04, 05", "at-repose", ()),
    *[("05", *_sweep_run(s)) for s in SWEEP_SLOPES if s not in (20.0, 30.0)],
    ("05", "below-repose", REFINED),
    ("05", "at-repose", REFINED),
    (HARD_CHAPTER, "at-repose", ("material.dilatancy_deg=0",)),
    (HARD_CHAPTER, "below-repose", ("material.dilatancy_deg=0",)),
    (HARD_CHAPTER, "at-repose", ("material.dilatancy_deg=10",)),
    (HARD_CHAPTER, "at-repose", ("material.dilatancy_deg=20",)),
    (HARD_CHAPTER, "below-repose", ("base.condition=frictionless",)),
    (HARD_CHAPTER, "at-repose", ("solver.degree=1",)),
]


# ------------------------------------------------------------------ chapter 5: apex refinement
#: apex and surface sizes (H) of the refinement levels of chapter 5, coarse to fine;
#: mesh.size stays that of the build (the scene's, or QUICK_MESH's in a QUICK build)
APEX_LEVELS = {"full": ((0.01, 0.03), (0.005, 0.015), (0.0025, 0.0075), (0.00125, 0.00375)),
               "quick": ((0.01, 0.03), (0.005, 0.015), (0.0025, 0.0075))}


def _apex_level(apex, surface):
    return (f"mesh.apex_size={apex:g}", f"mesh.surface_size={surface:g}")


def apex_levels():
    """[(apex_size, surface_size, overrides)] of this build's refinement study; the level
    that is the build's own mesh (scene or QUICK) and the one that is REFINED reuse those
    runs (the cache key is the resolved scene)."""
    mine = QUICK_MESH[1:] if quick() else ("mesh.apex_size=0.005", "mesh.surface_size=0.015")
    out = []
    for apex, surface in APEX_LEVELS["quick" if quick() else "full"]:
        extra = _apex_level(apex, surface)
        out.append((apex, surface, () if extra == mine else REFINED if extra == REFINED else extra))
    return out


#: registered for this build's mode only (chapter 10 runs every registered run)
BOOK_RUNS += [("05", scene, extra) for scene in ("below-repose", "at-repose")
              for _, _, extra in apex_levels() if extra not in ((), REFINED)]


# ------------------------------------------------------------------ chapter 7: the flow-rule study
# (one block: the runs and study sizes of chapter 7's flow-rule and existence sections;
#  the study logic is model.runs.flow_rule_study)
#: dilatancy angles of the flow-rule table (phi = 30 deg; psi = phi is the reference run)
FLOW_PSI = (0.0, 5.0, 15.0, 20.0)
#: a second continuation path for psi = 0: the dilatancy continuation alone (psi from phi down)
FLOW_DILATANCY_PATH = ("solver.dilatancy_continuation=always", "solver.viscous_continuation=never")
#: psi = 0 below repose also reached by lowering the cohesion from c_0 with gravity held
#: (model.runs.flow_rule_study.cohesion_reduction): a path that does not switch on a c = 0 pile
FLOW_REDUCTION_COHESIONS = (0.04, 0.02, 0.01, 0.005, 0.0025, 0.0)
#: the meshes on which the two extra psi = 0 paths (dilatancy only, cohesion reduction) run:
#: on the refined mesh each takes minutes and more than this chapter's share of the build
FLOW_SECOND_PATH_MESHES = ("scene mesh",)


def flow_meshes():
    """{label: mesh overrides} of the flow-rule table below repose: the scene mesh and
    ``REFINED`` in a full build; only the (QUICK) scene mesh in a QUICK build (the refined
    psi = 0 paths take minutes)."""
    return {"scene mesh": ()} if quick() else {"scene mesh": (), "apex and surface / 2": REFINED}


def flow_rule_runs():
    """[(label, scene, overrides, reference overrides, path)] of the flow-rule table: each
    psi < phi run with the registered psi = phi run on the same mesh (``flow_meshes``,
    below repose; the at-repose runs of the hard cases)."""
    rows = []
    for mesh_label, mesh in flow_meshes().items():
        for psi in FLOW_PSI:
            rows.append((f"θ = 20°, ψ = {psi:g}°, {mesh_label}", "below-repose", (*mesh, f"material.dilatancy_deg={psi:g}"),
                         mesh, "default"))
        if mesh_label in FLOW_SECOND_PATH_MESHES:
            rows.append((f"θ = 20°, ψ = 0°, {mesh_label}, dilatancy path", "below-repose",
                         (*mesh, "material.dilatancy_deg=0", *FLOW_DILATANCY_PATH), mesh, "dilatancy only"))
    for psi in (0.0, 10.0, 20.0):
        rows.append((f"θ = 30°, ψ = {psi:g}°, scene mesh", "at-repose", (f"material.dilatancy_deg={psi:g}",), (), "default"))
    return rows


#: existence at repose (c = 0, psi < phi): study sizes per build mode. Mesh levels of the
#: threshold slopes are (size, apex, surface) in H; cohesions in rho g H
FLOW_EXISTENCE = {
    "full": {"levels": ((0.12, 0.02, 0.06), (0.09, 0.015, 0.045), (0.06, 0.01, 0.03)),
             "bisections": 3, "threshold_psi": (0.0, 5.0, 15.0, 20.0),
             "cohesions": (0.04, 0.02, 0.01, 0.005, 0.0025, 0.00125), "sequence_psi": (0.0, 15.0, 30.0),
             "sequence_mesh": ("mesh.size=0.06", "mesh.apex_size=0.01", "mesh.surface_size=0.03"),
             "reduction_psi": (0.0, 15.0)},
    "quick": {"levels": ((0.2, 0.033, 0.1), (0.16, 0.027, 0.08), (0.12, 0.02, 0.06)),
              "bisections": 2, "threshold_psi": (0.0, 5.0, 15.0, 20.0),
              "cohesions": (0.04, 0.01, 0.0025), "sequence_psi": (0.0, 15.0, 30.0),
              "sequence_mesh": ("mesh.size=0.12", "mesh.apex_size=0.02", "mesh.surface_size=0.06"),
              "reduction_psi": (0.0,)},
}


def flow_existence_settings() -> dict:
    """The existence-study sizes of this build (``FLOW_EXISTENCE``)."""
    return dict(FLOW_EXISTENCE["quick" if quick() else "full"])


def level_overrides(level) -> tuple:
    size, apex, surface = level
    return (f"mesh.size={size:g}", f"mesh.apex_size={apex:g}", f"mesh.surface_size={surface:g}")



BOOK_RUNS += [(HARD_CHAPTER, scene, tuple(extra)) for _, scene, extra, _, _ in flow_rule_runs()
              if not any(s_ == scene and tuple(o) == tuple(extra) for _, s_, o in BOOK_RUNS)]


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


def _chapter_of(scene, extra):
    for chapter, s, o in BOOK_RUNS:
        if s == scene and tuple(o) == tuple(extra):
            return chapter
    raise KeyError(f"run {scene!r} {list(extra)} is not in report_helpers.BOOK_RUNS; add it there")


def overrides(scene: str, *extra: str) -> list[str]:
    """The overrides actually passed to the model for a registered run: in a QUICK build
    HARD (chapter 7) or, in a QUICK build, the QUICK meshes (and QUICK_HARD for chapter 7)
    first, then ``extra``."""
    hard = _chapter_of(scene, extra) == HARD_CHAPTER
    if not quick():
        return [*(HARD if hard else ()), *extra]
    return [*QUICK_MESH, *(QUICK_HARD if hard else ()), *extra]


def run(scene: str, *extra: str) -> pathlib.Path:
    """Folder of the finished run of ``scene`` with overrides ``extra`` (cached by
    ``model.runs.cache.cached_run``: computed only when scene content or model code changed).

    Only runs listed in :data:`BOOK_RUNS` are allowed, so that the reproducibility page
    lists every run the book shows."""
    return cached_run(scene, overrides(scene, *extra))


def command(scene: str, *extra: str) -> str:
    """The shell command that re-runs this scene into results/<scene>/."""
    sets = " ".join(f"--set {o}" for o in overrides(scene, *extra))
    return f".venv/bin/python -m model run {scene} {sets}".strip()


def summary(folder) -> dict:
    return json.loads((pathlib.Path(folder) / "summary.json").read_text())


def params_text(folder) -> str:
    """One line of parameters for a caption, read from the run's summary.json."""
    s = summary(folder)
    p = s["parameters"]
    g, m, me, b = p["geometry"], p["material"], p["mesh"], p["base"]
    psi = m["dilatancy_deg"]
    flow = "associated" if psi == m["friction_deg"] else "non-associated"
    stopped = "" if s["converged"] else f"; STOPPED at load factor {s['load_factor_reached']:.3g}"
    return (f"slope θ = {g['slope_deg']:g}°, friction φ = {m['friction_deg']:g}°, dilatancy ψ = {psi:g}° "
            f"({flow}), c = {m['cohesion']:g} ρgH, E = {m['E']:g} ρgH, ν = {m['nu']:g}, {b['condition']} base; "
            f"P{p['solver']['degree']}, {s['mesh']['cells']} cells per half pile (mesh.size {me['size']:g} H, "
            f"apex {me.get('apex_size', me['size']):g} H), {p['loading']['steps']} load steps" + stopped)


def glue_figure(name: str, fig) -> None:
    """Glue a matplotlib figure or an IPython Image for a ``{glue:figure}`` directive."""
    from myst_nb import glue
    glue(name, fig, display=False)
    if hasattr(fig, "savefig"):
        import matplotlib.pyplot as plt
        plt.close(fig)


# ------------------------------------------------------------------ fields on the mesh
def _quiet_vtk():
    """Context: silence VTK's warnings while reading fields.xdmf (the file is written so
    that VTK has none; a reader of an older run folder may still warn)."""
    import vtk

    @contextlib.contextmanager
    def ctx():
        previous = vtk.vtkObject.GetGlobalWarningDisplay()
        vtk.vtkObject.GlobalWarningDisplayOff()
        try:
            yield
        finally:
            vtk.vtkObject.SetGlobalWarningDisplay(previous)
    return ctx()


def pile_grid(folder):
    """The whole pile at the run's last time value as a pyvista grid with cell data for
    plotting, read from the run's fields.xdmf (the whole pile, mirrored by the model when
    the half was computed; see model/runs/field_series.py).

    Cell fields: ``plastic`` (area fraction of the cell at yield), ``eps_p`` (equivalent
    plastic strain), and the cell-averaged stresses converted to the paper frame by
    wedge_theory.fe_to_paper and divided by rho g H: ``s_rr``, ``s_rz``, ``s_zz``
    (compression positive) and ``mc``, the mobilised in-plane Mohr-Coulomb ratio
    m / sin(phi) (1 at yield). Lengths in H."""
    import pyvista as pv
    folder = pathlib.Path(folder)
    s = summary(folder)
    p = s["parameters"]
    H, gamma = p["geometry"]["height"], p["loading"]["unit_weight"]
    with _quiet_vtk():
        reader = pv.get_reader(folder / "fields.xdmf")
        reader.set_active_time_value(reader.time_values[-1])
        source = reader.read()
    grid = pv.UnstructuredGrid(source.cells, source.celltypes, np.asarray(source.points).copy())
    grid.cell_data["plastic"] = np.asarray(source.cell_data["plastic_area_fraction"])
    grid.cell_data["eps_p"] = np.asarray(source.cell_data["equivalent_plastic_strain"])
    mean = np.column_stack([np.asarray(source.cell_data[k]) for k in ("sxx", "syy", "szz", "sxy")])
    centres = np.asarray(grid.cell_centers().points)
    _, _, s_paper = wt.fe_to_paper(centres[:, 0], centres[:, 1], mean, H)
    s_paper = s_paper / (gamma * H)
    for k, name in enumerate(("s_rr", "s_rz", "s_zz")):
        grid.cell_data[name] = s_paper[:, k]
    grid.cell_data["mc"] = np.nan_to_num(wt.mohr_coulomb_ratio(s_paper, p["material"]["friction_deg"]),
                                         nan=0.0, posinf=0.0)
    grid.points[:] = grid.points / H
    grid.field_data["slope_deg"] = [p["geometry"]["slope_deg"]]
    grid.field_data["friction_deg"] = [p["material"]["friction_deg"]]
    return grid


def apex_zoom(grid, depth):
    """The cells of a whole-pile grid within ``depth`` (in H) below the apex."""
    top = grid.bounds[3]
    centres = np.asarray(grid.cell_centers().points)
    sub = grid.extract_cells(np.flatnonzero(centres[:, 1] > top - depth))
    sub.field_data.update({k: grid.field_data[k] for k in grid.field_data})
    return sub


def md_table(headers, rows):
    """A Markdown table (rendered by the book as MyST) from a header list and row lists."""
    from IPython.display import Markdown

    def cell(v):
        if isinstance(v, float):
            return "–" if not math.isfinite(v) else f"{v:.4g}"
        return "–" if v is None else str(v).replace("|", "\\|")
    lines = ["| " + " | ".join(cell(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return Markdown("\n".join(lines))


# ------------------------------------------------------------------ findings
HOLDS_TEXT = {True: "yes", False: "no", None: "not resolved in this build"}


class Finding:
    """One row of a chapter's Findings table: a claim, the number it rests on (as text,
    formatted from a computed value), the criterion stated on the page, and whether it
    holds in this build (True, False, or None: not resolved by this build's numbers)."""

    def __init__(self, claim: str, measured: str, criterion: str, holds):
        if holds is not None and not isinstance(holds, (bool, np.bool_)):
            raise TypeError(f"holds must be True, False or None, not {holds!r}")
        self.claim, self.measured, self.criterion = claim, measured, criterion
        self.holds = None if holds is None else bool(holds)


def verdict(holds, yes: str, no: str, unresolved: str = "is not resolved in this build") -> str:
    """The wording of a conclusion, chosen by the measured ``holds`` (True/False/None)."""
    if holds is None:
        return unresolved
    return yes if holds else no


def findings_table(findings):
    """The Findings table that ends a chapter: claim | measured | criterion | holds."""
    return md_table(["claim", "measured", "criterion", "holds"],
                    [[f.claim, f.measured, f.criterion, HOLDS_TEXT[f.holds]] for f in findings])


#: panel presets: field -> (colour-bar label, colormap, colour limits or None)
FIELDS = {
    "s_zz": ("$s_{zz}/\\rho g H$ (vertical; compression +)", "viridis", None),
    "s_rr": ("$s_{rr}/\\rho g H$ (horizontal; compression +)", "viridis", None),
    "s_rz": ("$s_{rz}/\\rho g H$ (shear, paper frame)", "coolwarm", "symmetric"),
    "mc": ("$m/\\sin\\varphi$ (mobilised friction; 1 = yield)", "magma", (0.0, 1.0)),
    "plastic": ("plastic fraction of the cell", None, (0.0, 1.0)),
    "eps_p": ("equivalent plastic strain (dimensionless)", "inferno", None),
}

#: elastic -> partly plastic -> plastic cells
PLASTIC_COLORS = ("#e6e6e6", "#f2c879", "#e07b39")


def _colormap(name):
    import matplotlib as mpl
    if name is None:
        return mpl.colors.LinearSegmentedColormap.from_list("plastic", PLASTIC_COLORS, N=256)
    return mpl.colormaps[name]


def _render_on_mesh(grid, scalars, cmap, clim, extra=(), edges=False, width_px=1500):
    """Off-screen pyvista render of cell data ``scalars`` on ``grid`` (flat colours, no
    lighting), with an orthographic camera set so that the image maps exactly onto
    ``extent`` = (x0, x1, y0, y1) in the grid's units (H). ``extra``: (pyvista mesh,
    colour, line width) drawn on top. Returns (RGB array, extent)."""
    import pyvista as pv
    b = grid.bounds
    w, h = (b[1] - b[0]) * 1.03, (b[3] - b[2]) * 1.06
    cx, cy = 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])
    ppu = width_px / w
    size = (int(round(w * ppu)), int(round(h * ppu)))
    p = pv.Plotter(off_screen=True, window_size=size)
    p.set_background("white")
    p.add_mesh(grid, scalars=scalars, cmap=cmap, clim=clim, show_scalar_bar=False, lighting=False,
               show_edges=edges, edge_color="#9a9a9a", line_width=0.3, n_colors=256)
    for mesh, color, lw in extra:
        p.add_mesh(mesh, color=color, line_width=lw, lighting=False)
    p.camera_position = [(cx, cy, 10.0), (cx, cy, 0.0), (0.0, 1.0, 0.0)]
    p.camera.parallel_projection = True
    p.camera.parallel_scale = 0.5 * size[1] / ppu
    img = p.screenshot(return_img=True)
    p.close()
    half_w = 0.5 * size[0] / ppu
    return img, (cx - half_w, cx + half_w, cy - 0.5 * size[1] / ppu, cy + 0.5 * size[1] / ppu)


def _panel(fig, ax, img, extent, cmap, clim, label, title):
    import matplotlib as mpl
    ax.imshow(img, extent=extent, interpolation="lanczos")
    ax.set_xlabel("x / H  (FE frame, axis at x = 0)")
    ax.set_ylabel("y / H")
    ax.set_title(title, fontsize=10, loc="left")
    sm = mpl.cm.ScalarMappable(norm=mpl.colors.Normalize(*clim), cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, fraction=0.025, pad=0.01)
    cb.set_label(label, fontsize=8)
    return cb


def _aspect_figure(grid, n_rows, width=11.0):
    import matplotlib.pyplot as plt
    b = grid.bounds
    aspect = (b[1] - b[0]) / (b[3] - b[2])
    row = max(1.9, width / aspect * 1.05 + 0.7)
    fig, axes = plt.subplots(n_rows, 1, figsize=(width, row * n_rows), squeeze=False, layout="constrained")
    return fig, axes[:, 0]


def render_fields(folder, fields=("s_zz", "s_rr", "s_rz", "mc"), grid=None):
    """pyvista off-screen renders of cell fields on the mesh (one panel per field, placed
    in matplotlib axes with x / H, y / H and a colour bar). Returns the figure."""
    grid = pile_grid(folder) if grid is None else grid
    fig, axes = _aspect_figure(grid, len(fields))
    for ax, name in zip(axes, fields):
        label, cmap_name, clim = FIELDS[name]
        values = np.asarray(grid.cell_data[name])
        if clim == "symmetric":
            a = float(np.max(np.abs(values))) or 1.0
            clim = (-a, a)
        elif clim is None:
            clim = (float(values.min()), float(values.max()))
        cmap = _colormap(cmap_name)
        img, extent = _render_on_mesh(grid, name, cmap, clim)
        _panel(fig, ax, img, extent, cmap, clim, label, label)
    return fig


def slip_line_segments(grid, spacing=0.05, min_plastic=0.5):
    """Line segments of both slip-line families at plastic cells, on a sampling grid.

    The directions are wedge_theory.slip_line_angles_deg of the cell's paper-frame stress
    (angles from the downward vertical, positive outward); 'minus' is the family that is
    vertical at repose, 'plus' the one parallel to the surface there. One segment per
    square of side ``spacing`` (the plastic cell nearest the square's centre). Returns
    {family: points (2M, 3)} in the FE frame, lengths in H."""
    centres = np.asarray(grid.cell_centers().points)[:, :2]
    plastic = np.flatnonzero(np.asarray(grid.cell_data["plastic"]) >= min_plastic)
    if plastic.size == 0:
        return {"minus": np.zeros((0, 3)), "plus": np.zeros((0, 3))}
    key = np.floor(centres[plastic] / spacing).astype(np.int64)
    dist = np.linalg.norm(centres[plastic] - (key + 0.5) * spacing, axis=1)
    # nearest plastic cell to the centre of each occupied square
    order = np.lexsort((dist, key[:, 1], key[:, 0]))
    k_sorted = key[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(k_sorted[1:] != k_sorted[:-1], axis=1)
    cells = plastic[order[first]]
    s = np.column_stack([np.asarray(grid.cell_data[k])[cells] for k in ("s_rr", "s_rz", "s_zz")])
    angles = wt.slip_line_angles_deg(s, float(grid.field_data["friction_deg"][0]))
    side = np.where(centres[cells, 0] < 0, -1.0, 1.0)
    out = {}
    for family in ("minus", "plus"):
        beta = np.radians(getattr(angles, f"{family}_deg"))
        d = 0.42 * spacing * np.column_stack([side * np.sin(beta), -np.cos(beta)])  # paper -> FE (y up)
        pts = np.zeros((2 * len(cells), 3))
        pts[0::2, :2], pts[1::2, :2] = centres[cells] - d, centres[cells] + d
        out[family] = pts
    return out


SLIP_COLORS = {"minus": "#c00000", "plus": "#1f4fbf"}


def render_plastic_zone(folder, wedge_angles_deg=(), spacing=None, grid=None, ax=None, title=None):
    """Plastic zone on the mesh (pyvista render, mesh edges shown) with both slip-line
    families drawn as line glyphs at plastic cells (red: the family vertical at repose;
    blue: the family parallel to the surface at repose) and, for each angle in
    ``wedge_angles_deg``, the straight line from the apex at that angle below the free
    surface (an outer-wedge boundary from model.analysis.wedge_analysis). Returns the figure."""
    import pyvista as pv
    grid = pile_grid(folder) if grid is None else grid
    b = grid.bounds
    spacing = spacing or 0.09 * (b[3] - b[2])
    extra = []
    for family, pts in slip_line_segments(grid, spacing=spacing).items():
        if len(pts):
            extra.append((pv.line_segments_from_points(pts), SLIP_COLORS[family], 2.5))
    theta, top = float(grid.field_data["slope_deg"][0]), b[3]
    for angle in wedge_angles_deg:
        a = math.radians(theta + angle)
        length = top / math.sin(a)
        for side in (1.0, -1.0):
            extra.append((pv.Line((0.0, top, 0.0), (side * length * math.cos(a), top - length * math.sin(a), 0.0)),
                          "black", 2.5))
    cmap = _colormap(None)
    img, extent = _render_on_mesh(grid, "plastic", cmap, (0.0, 1.0), extra=extra, edges=True)
    if ax is None:
        fig, axes = _aspect_figure(grid, 1)
        ax = axes[0]
    else:
        fig = ax.figure
    _panel(fig, ax, img, extent, cmap, (0.0, 1.0), "plastic fraction of the cell",
           title or "plastic zone; slip lines: red = family vertical at repose, blue = surface-parallel family")
    return fig


# ------------------------------------------------------------------ matplotlib plots
def step_history(step) -> list[tuple[str, list]]:
    """The Newton history of one load-step attempt as [(label, residual norms)] pieces:
    one piece for a plain attempt; for an attempt that went through the solver's
    dilatancy or viscoplastic continuation (``steps[].stages`` in summary.json), the first
    plain attempt and then one piece per stage (label 'ψ = ...', 'β = ...', or 'inviscid')."""
    stages = step.get("stages") or []
    if not stages:
        return [("", list(step["residual_norms"]))]
    pieces = []
    for stage in stages:
        if "first_attempt" in stage:
            pieces.append(("plain Newton", list(stage["first_attempt"])))
        elif "dilatancy_deg" in stage:  # a stage of the dilatancy continuation
            pieces.append((f"ψ = {stage['dilatancy_deg']:g}", list(stage["residual_norms"])))
        else:
            beta = stage.get("beta")
            pieces.append(("inviscid" if beta is None else f"β = {beta:g}", list(stage["residual_norms"])))
    return pieces


def plot_newton(ax, folder, label=None, failed_too=True, annotate_stages=True):
    """Residual norm against Newton iteration for every load-step attempt of a run
    (summary.json steps[]; dashed: attempts that did not converge and were cut). An
    attempt that went through the viscoplastic continuation is drawn as its stages one
    after the other, iterations counted on, with the stage named at its start."""
    import matplotlib as mpl
    s = summary(folder)
    steps = s["steps"]
    staged = any(st.get("stages") for st in steps)
    cmap = mpl.colormaps["viridis"]
    for i, st in enumerate(steps):
        if not st["residual_norms"] or (not st["converged"] and not failed_too):
            continue
        color = cmap(i / max(1, len(steps) - 1))
        offset, first = 0, True
        for name, norms in step_history(st):
            if not norms:
                continue
            x = np.arange(offset, offset + len(norms))
            ax.semilogy(x, norms, "-" if st["converged"] else "--", marker=".", ms=3, color=color,
                        label=(f"λ = {st['load_factor']:.3g}" + ("" if st["converged"] else " (failed)")) if first else None)
            if name and annotate_stages and i == 0:
                ax.annotate(name, (x[0], norms[0]), fontsize=6, rotation=60, color="0.3",
                            xytext=(2, 4), textcoords="offset points")
            offset += len(norms)
            first = False
    ax.set_xlabel("Newton iteration" + (" (stages of a continued step counted on)" if staged else ""))
    ax.set_ylabel("‖R‖ (units of ρgH², per unit thickness)")
    ax.set_title(label or s["scene"], fontsize=10)
    ax.grid(True, which="both", alpha=0.3)


def observed_order(norms) -> float:
    """Convergence order from the last three residual norms of a Newton history,
    log(r_k+1 / r_k) / log(r_k / r_k-1) (2 for quadratic, 1 for linear convergence)."""
    r = [float(v) for v in norms[-3:]]
    if len(r) < 3 or min(r) <= 0 or r[1] == r[0]:
        return float("nan")
    return math.log(r[2] / r[1]) / math.log(r[1] / r[0])


def base_profile(folder):
    """Quadrature points of the cells on the base: x / H and s_zz / (rho g H) (= -syy,
    compression positive), and y / H of those points (sorted by x). From stress_qp.npz;
    a half-pile run's npz already holds both flanks."""
    grid = pile_grid(folder)
    s = summary(folder)
    H = s["parameters"]["geometry"]["height"]
    gamma = s["parameters"]["loading"]["unit_weight"]
    # cells with an edge on y = 0 (two vertices on the base)
    conn = grid.cell_connectivity.reshape(-1, 3)
    on_base = (np.abs(grid.points[conn, 1]) < 1e-12).sum(axis=1) >= 2
    with np.load(pathlib.Path(folder) / "stress_qp.npz") as d:
        x, stress = d["x"], d["stress"]
    cells = np.asarray(grid.find_containing_cell(np.column_stack([x / H, np.zeros(len(x))])))
    sel = (cells >= 0) & on_base[np.clip(cells, 0, None)]
    order = np.argsort(x[sel, 0])
    return x[sel, 0][order] / H, -stress[sel, 1][order] / (gamma * H), x[sel, 1][order] / H


#: a base-pressure maximum off the axis and more than this share above the centre value
#: is a central dip (base_summary)
DIP_SHARE = 0.02


def base_summary(folder) -> dict:
    """Numbers of the base-pressure profile (compression positive, units of rho g H): the
    value under the apex (mean of the six points nearest the axis), the maximum and its
    |x| / H, the ratio to the column weight under the apex, and a sentence saying whether
    the maximum is on the axis or off it (a central dip)."""
    xb, szz, yb = base_profile(folder)
    theta = summary(folder)["parameters"]["geometry"]["slope_deg"]
    near = np.argsort(np.abs(xb))[:6]
    centre, i_max = float(szz[near].mean()), int(np.argmax(szz))
    x_max = float(abs(xb[i_max]))
    column = np.clip(1.0 - np.abs(xb) * math.tan(math.radians(theta)), 0, None)
    above = np.abs(xb[(szz > column) & (column > 0.05)])
    # an off-axis maximum more than DIP_SHARE above the centre value is a dip
    dip = x_max > 0.05 and szz[i_max] > (1 + DIP_SHARE) * centre
    shape = (f"the maximum is off the axis, at |x| ≈ {x_max:.2f} H, more than {100 * DIP_SHARE:g} % above the "
             "centre value: a central dip" if dip else
             f"the maximum (at |x| ≈ {x_max:.2f} H) is within 0.05 H of the axis or less than "
             f"{100 * DIP_SHARE:g} % above the centre value: no central dip")
    return {"centre": centre, "max": float(szz[i_max]), "x_max": x_max, "centre_over_column": centre / 1.0,
            "above_column_from": float(above.min()) if above.size else None, "y_top": float(yb.max()),
            "shape": shape}


def plot_base_pressure(ax, folder, label=None):
    """s_zz / (rho g H) at the quadrature points of the base cells against x / H, with the
    weight of the column above, (H - |x| tan theta) / H, for reference."""
    xb, szz, yb = base_profile(folder)
    s = summary(folder)
    theta = s["parameters"]["geometry"]["slope_deg"]
    ax.plot(xb, szz, ".", ms=3, label=label or "FE, quadrature points of the base cells")
    xx = np.linspace(xb.min(), xb.max(), 400)
    ax.plot(xx, np.clip(1.0 - np.abs(xx) * math.tan(math.radians(theta)), 0, None), "k--", lw=1,
            label="column weight ρg(H − |x| tan θ)")
    ax.set_xlabel("x / H  (FE frame, axis at x = 0)")
    ax.set_ylabel("s_zz / (ρgH) = −σ_yy / (ρgH)  (compression +)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return float(yb.max())


def plot_profiles(axes, ss, roots=None, every=1):
    """Self-similarity: f_ij = s_ij / z against S / S0 at every resolved depth of a
    wedge_analysis.SelfSimilarity (one axis per component rr, rz, zz), coloured by depth;
    dashed/dotted: the analytic wedge f = k (1 - S/S0) of the active/passive root."""
    import matplotlib as mpl
    depths = ss.depths
    res = np.flatnonzero(ss.resolved)[::every]
    norm = mpl.colors.LogNorm(vmin=depths.min(), vmax=depths.max())
    cmap = mpl.colormaps["plasma"]
    names = ("f_rr = s_rr / z", "f_rz = s_rz / z", "f_zz = s_zz / z")
    for c, ax in enumerate(axes):
        for k in res:
            ax.plot(ss.s_centres, ss.profiles[k, :, c], "-", lw=1, color=cmap(norm(depths[k])))
        if roots is not None:
            sg = np.linspace(0, 1, 50)
            ax.plot(sg, roots.active[c] * (1 - sg), "k--", lw=1, label="wedge, active root")
            ax.plot(sg, roots.passive[c] * (1 - sg), "k:", lw=1.4, label="wedge, passive root")
        ax.set_xlabel("S / S0 = r tan θ / z  (0 axis, 1 surface)")
        ax.set_ylabel(f"{names[c]}  (dimensionless, compression +)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    return sm


def plot_wedge_schematic(ax, slope_deg, friction_deg, opening_deg, root="active", spacing=0.12):
    """Sketch of the right half of a pile (FE frame, lengths in H) with an outer wedge of
    ``opening_deg`` below the free surface (the extent is a free parameter of the theory:
    the value is illustrative) and the slip-line families of the analytic wedge of
    ``root`` (wedge_theory.wedge_k, slip_line_angles_deg) drawn on a grid of points."""
    t = math.tan(math.radians(slope_deg))
    L = 1.0 / t
    ax.fill([0, L, 0], [0, 0, 1], color="#f3f3f3", ec="k", lw=1)
    a = math.radians(slope_deg + opening_deg)
    xb = min(L, 1.0 / math.tan(a)) if a < math.pi / 2 else 0.0
    ax.fill([0, L, xb], [1, 0, 1 - xb * math.tan(a)], color="#f2c879", alpha=0.6, lw=0)
    ax.plot([0, xb], [1, 1 - xb * math.tan(a)], "k--", lw=1)
    k = getattr(wt.wedge_k(slope_deg, friction_deg), root)
    ang = wt.slip_line_angles_deg(k, friction_deg)
    for gx in np.arange(spacing / 2, L, spacing):
        for gy in np.arange(spacing / 2, 1, spacing):
            r, z = gx, 1 - gy
            psi_s = math.degrees(math.atan2(z, r)) - slope_deg
            if z <= r * t or psi_s > opening_deg:
                continue
            for beta, color in ((ang.minus_deg, SLIP_COLORS["minus"]), (ang.plus_deg, SLIP_COLORS["plus"])):
                b = math.radians(float(beta))
                d = 0.4 * spacing * np.array([math.sin(b), -math.cos(b)])
                ax.plot([gx - d[0], gx + d[0]], [gy - d[1], gy + d[1]], color=color, lw=1.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x / H = r / H")
    ax.set_ylabel("y / H = 1 − z / H")


def pct(v, digits=2):
    """A relative error as a percentage ('–' for None or NaN)."""
    return "–" if v is None or not math.isfinite(v) else f"{100 * v:.{digits}f} %"


def deg(v):
    """An angle in degrees ('–' for None or NaN)."""
    return "–" if v is None or not math.isfinite(v) else f"{v:.2f}°"


def wedge_depth_table(rows):
    """Markdown table of model.analysis.wedge_analysis.wedge_by_depth rows: per depth window, the
    plastic sector attached to the free surface (its opening angle below the surface), the
    plastic zone attached to the axis, and the k fit in the sector against both roots."""
    out = []
    for r in rows:
        lo, hi = r["depth_window"]
        out.append([f"{lo:g}–{hi:g}", r["n_points"], "yes" if r["resolved"] else "no",
                    "–" if not r["exists"] else f"{r['opening_angle_deg']:.0f}°",
                    f"{r['axis_zone_deg']:.0f}°", r["matched_root"] or "–", pct(r["rel_to_active"]),
                    pct(r["rel_to_passive"]), deg(r["tilt_fe_deg"]), deg(r["tilt_analytic_deg"])])
    return md_table(["z / H", "points", "resolved", "surface sector", "axis zone", "nearer root",
                     "Δk active", "Δk passive", "tilt FE", "tilt theory"], out)


# ------------------------------------------------------------------ a pile's findings
#: the near-apex depth window (z / H) of chapters 3-5
NEAR_APEX_WINDOW = (0.02, 0.05)
#: the surface zone "thins" when its opening in the deepest resolved window is below this
#: share of its opening in the shallowest resolved one
THIN_SHARE = 0.5
#: thinning is measured only from a surface sector wider than this (two 2-degree sectors
#: of wedge_by_depth): one sector is the detection's own resolution
MIN_THIN_OPENING_DEG = 4.0
#: global equilibrium: |base reaction / weight - 1| below this
EQUILIBRIUM_TOL = 1e-8


def window_text(row) -> str:
    """'0.02–0.05 H' for a wedge_by_depth row."""
    return f"{row['depth_window'][0]:g}–{row['depth_window'][1]:g} H"


def pile_findings(folder, rows) -> tuple[list, dict]:
    """Findings of one gravity pile (chapters 3 and 4) from its run folder and its
    ``model.analysis.wedge_analysis.wedge_by_depth`` rows, using only the RESOLVED depth windows:
    C2 (a plastic sector attached to the free surface in every resolved window), does
    the surface sector thin with depth (THIN_SHARE, shallowest against deepest resolved
    window), is there a plastic zone attached to the axis in some resolved window, is the
    base pressure under the apex below the column weight, and is global equilibrium met
    (EQUILIBRIUM_TOL). Returns (findings, texts): ``texts`` are the sentences the page
    glues, chosen from the same numbers."""
    s = summary(folder)
    resolved = [r for r in rows if r["resolved"]]
    first, deep = (resolved[0], resolved[-1]) if resolved else (None, None)
    opening = lambda r: (r["opening_angle_deg"] or 0.0) if r["exists"] else 0.0
    with_sector = [r for r in resolved if r["exists"]]
    everywhere = None if not resolved else len(with_sector) == len(resolved)
    thins = None if first is None or opening(first) <= MIN_THIN_OPENING_DEG or first is deep else bool(
        opening(deep) < THIN_SHARE * opening(first))
    span = 90.0 - s["parameters"]["geometry"]["slope_deg"]
    # a separate axis zone: attached to the axis, and an elastic gap between it and the surface sector
    axis_rows = [r for r in resolved if r["axis_zone_deg"] > 0 and opening(r) + r["axis_zone_deg"] < span]
    axis = None if not resolved else bool(axis_rows)
    widest_axis = max(axis_rows, key=lambda r: r["axis_zone_deg"]) if axis_rows else None
    base = base_summary(folder)
    eq = s["equilibrium"]["relative_error"]
    flow = s["parameters"]["material"]
    flow_text = "ψ = φ" if flow["dilatancy_deg"] == flow["friction_deg"] else f"ψ = {flow['dilatancy_deg']:g}°"
    findings = [
        Finding(f"C2's conclusion in this model ({flow_text}; its premise, the scaling form, is tested in "
                "chapter 5): a plastic sector is attached to the free surface at every resolved depth", "–" if not resolved else
                f"in {len(with_sector)} of {len(resolved)} resolved windows "
                f"({window_text(first)} to {window_text(deep)})",
                "every resolved window has a surface sector (first 2° sector more than half plastic)", everywhere),
        Finding("the surface sector thins with depth",
                "–" if first is None else f"{opening(first):.0f}° at {window_text(first)}, "
                                          f"{opening(deep):.0f}° at {window_text(deep)}",
                f"deepest resolved opening < {THIN_SHARE:g} × shallowest resolved opening (measured when the "
                f"shallowest is wider than {MIN_THIN_OPENING_DEG:g}°)", thins),
        Finding("a separate plastic zone (an elastic gap between it and the surface sector) is attached to "
                "the axis",
                "–" if not resolved else (f"in {len(axis_rows)} of {len(resolved)} resolved windows, widest "
                                          f"{widest_axis['axis_zone_deg']:.0f}° at {window_text(widest_axis)}"
                                          if widest_axis else "in no resolved window"),
                "axis zone wider than 0° and axis zone + surface sector < 90° − θ in a resolved window", axis),
        Finding("the base pressure under the apex is below the column weight (arching)",
                f"{base['centre']:.3f} ρgH against 1 ρgH", "centre value < 1", bool(base["centre"] < 1.0)),
        Finding("global equilibrium: base reaction = weight", f"{eq:.1e} (relative)",
                f"< {EQUILIBRIUM_TOL:g}", bool(eq < EQUILIBRIUM_TOL)),
    ]
    texts = {
        "resolved": ("no depth window is resolved by this mesh" if not resolved else
                     f"the mesh resolves the windows from {window_text(first)} to {window_text(deep)}"),
        "surface": verdict(everywhere,
                           f"a plastic sector is attached to the free surface in every resolved window "
                           f"({opening(first):.0f}° wide at {window_text(first)})" if first else "",
                           f"a plastic sector is attached to the free surface in only {len(with_sector)} of "
                           f"{len(resolved)} resolved windows",
                           "no window is resolved, so the surface sector is not measured"),
        "thinning": verdict(thins, f"it thins with depth, to {opening(deep):.0f}° at {window_text(deep)}"
                            if deep else "",
                            f"it does not thin with depth ({opening(deep):.0f}° at {window_text(deep)})"
                            if deep else "", "its thinning is not measured (fewer than two resolved windows)"),
        "axis": verdict(axis, f"a separate plastic zone is attached to the axis in {len(axis_rows)} of "
                              f"{len(resolved)} resolved windows (widest {widest_axis['axis_zone_deg']:.0f}° at "
                              f"{window_text(widest_axis)})" if widest_axis else "",
                        "no plastic zone is attached to the axis in any resolved window",
                        "the axis zone is not measured"),
    }
    return findings, texts


# ------------------------------------------------------------------ tangent check
def fd_tangent_errors(material, n=2000, seed=0, rel_step=1e-6):
    """Consistent tangent of material.return_map against central finite differences of
    stress(strain) = return_map(C strain).stress, at n random trial strains.
    Returns {return type name: max relative error} over the points whose return type does
    not change under the perturbation."""
    from model.constitutive.material import RETURN_TYPE_NAMES
    rng = np.random.default_rng(seed)
    C = material.elastic_stiffness()
    # trial stresses of both signs: every return type occurs (apex: tensile mean stress)
    trial = rng.normal(size=(n, 4)) * np.array([1.0, 1.0, 1.0, 0.7]) - np.array([0.6, 0.6, 0.6, 0.0])
    eps = trial @ np.linalg.inv(C).T
    h = rel_step * np.abs(eps).max(axis=1)
    base = material.return_map(eps @ C.T)
    pert = np.einsum("n,ij->nij", h, np.eye(4))
    plus = material.return_map((eps[:, None, :] + pert).reshape(-1, 4) @ C.T)
    minus = material.return_map((eps[:, None, :] - pert).reshape(-1, 4) @ C.T)
    D_fd = np.transpose((plus.stress - minus.stress).reshape(n, 4, 4) / (2 * h[:, None, None]), (0, 2, 1))
    stable = (np.all(plus.return_type.reshape(n, 4) == base.return_type[:, None], axis=1)
              & np.all(minus.return_type.reshape(n, 4) == base.return_type[:, None], axis=1))
    err = np.abs(D_fd - base.tangent).max(axis=(1, 2)) / np.abs(C).max()
    out = {}
    for code, name in RETURN_TYPE_NAMES.items():
        m = stable & (base.return_type == code)
        out[name] = (int(m.sum()), float(err[m].max()) if m.any() else float("nan"))
    return out


# ------------------------------------------------------------------ reproducibility
BUILD_LOG = REPO / "results" / "book-builds.jsonl"
BUILD_RECORD = BOOK_DIR / "_build" / "build-record.md"


def machine() -> dict:
    cpu = platform.processor() or ""
    with contextlib.suppress(OSError):
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mem = ""
    with contextlib.suppress(OSError, IndexError, ValueError):
        kb = int(pathlib.Path("/proc/meminfo").read_text().split("MemTotal:")[1].split()[0])
        mem = f"{kb / 2**20:.1f} GiB"
    os_name = ""
    with contextlib.suppress(OSError):
        for line in pathlib.Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                os_name = line.split("=", 1)[1].strip('"')
    return {"os": os_name, "kernel": platform.release(), "cpu": cpu, "cores": os.cpu_count(),
            "memory": mem, "python": sys.version.split()[0]}


def previous_builds(limit=8) -> list[dict]:
    if not BUILD_LOG.exists():
        return []
    lines = [ln for ln in BUILD_LOG.read_text().splitlines() if ln.strip()]
    return [json.loads(ln) for ln in lines[-limit:]]


def write_build_record() -> None:
    """Write book/_build/build-record.md from results/book-builds.jsonl; the
    reproducibility page includes it (Sphinx re-reads the page when it changes)."""
    builds = previous_builds()
    if builds:
        last = builds[-1]
        lines = [f"The last `make report` completed before this build finished at {last['finished']} "
                 f"({last['mode']} build) and took **{last['seconds']:.0f} s**. The builds recorded on this "
                 "machine (`results/book-builds.jsonl`; build and check, set-up excluded):", "",
                 "| finished | mode | seconds | code and helpers stamp |", "|---|---|---|---|"]
        lines += [f"| {b['finished']} | {b['mode']} | {b['seconds']:.0f} | `{b.get('stamp', '')}` |"
                  for b in reversed(builds)]
    else:
        lines = ["No earlier `make report` is recorded on this machine (`results/book-builds.jsonl` does not "
                 "exist): this is the first build; its time is printed at the end of `make report` and will "
                 "appear here in the next build."]
    BUILD_RECORD.parent.mkdir(parents=True, exist_ok=True)
    text = "\n".join(lines) + "\n"
    if not BUILD_RECORD.exists() or BUILD_RECORD.read_text() != text:
        BUILD_RECORD.write_text(text)


def page_times() -> list[tuple[str, float]]:
    """(page, execution seconds) of every page in the book's execution cache
    (book/_build/.jupyter_cache, written by myst-nb), in page order."""
    cache_dir = BOOK_DIR / "_build" / ".jupyter_cache"
    if not cache_dir.is_dir():
        return []
    from jupyter_cache import get_cache
    cache = get_cache(str(cache_dir))
    times = {}
    for record in cache.list_cache_records():
        name = pathlib.Path(record.uri).stem
        seconds = (record.data or {}).get("execution_seconds")
        if seconds is not None:
            times[name] = float(seconds)
    return sorted(times.items())


def record_build(seconds: float, mode: str, stamp: str = "") -> None:
    """Append this build to results/book-builds.jsonl and refresh the build record."""
    BUILD_LOG.parent.mkdir(parents=True, exist_ok=True)
    entry = {"finished": time.strftime("%Y-%m-%d %H:%M:%S %z"), "mode": mode, "seconds": round(seconds, 1),
             "stamp": stamp}
    with BUILD_LOG.open("a") as fh:
        fh.write(json.dumps(entry) + "\n")
    write_build_record()


def _main(argv):
    if argv[:1] == ["write-record"] and len(argv) == 1:
        write_build_record()
        return 0
    if argv[:1] == ["record-build"] and len(argv) in (3, 4):
        record_build(float(argv[1]), argv[2], argv[3] if len(argv) == 4 else "")
        for page, page_seconds in page_times():
            print(f"report: page {page:24s} executed in {page_seconds:7.1f} s (last execution)")
        print(f"report: the build took {float(argv[1]):.0f} s ({argv[2]}; set-up excluded); "
              f"recorded in {BUILD_LOG.relative_to(REPO)}")
        return 0
    print("usage: report_helpers.py write-record | record-build SECONDS MODE [STAMP]", file=sys.stderr)
    return 2



# ============================================================================ root selection
# The runs and helpers of the chapter "What selects the root" (book/06-root-selection.md):
# piles poured in layers (model.runs.studies.pour_run), the filler-stiffness study and the
# elastic states that explain the root. Kept in this one block.

#: the pour meshes, full build: apex 0.0025 H (half the scenes'; the layers of N = 40 are
#: then more than 3 elements thick at 0.03 H), the scene's surface size 0.015 H, far field
#: 0.06 H; QUICK build: its own coarse meshes with the far field 0.06 H
POUR_MESH_FULL = ("mesh.size=0.06", "mesh.apex_size=0.0025")
POUR_MESH_QUICK = ("mesh.size=0.06",)
POUR_MESH = POUR_MESH_QUICK if quick() else POUR_MESH_FULL
#: the pour study of each build mode: slopes, numbers of layers, the filler study (layers,
#: stiffnesses; 1e-4 is the default and a run of the main study), the Poisson test
POUR = {
    "full": {"slopes": (20.0, 25.0, 30.0), "layers": (1, 5, 10, 20, 40), "filler_layers": 10,
             "fillers": (1e-3, 1e-4, 1e-5, 1e-6), "explain_layers": 10},
    "quick": {"slopes": (20.0, 30.0), "layers": (1, 5, 10), "filler_layers": 5,
              "fillers": (1e-3, 1e-4, 1e-5), "explain_layers": 5},
}
#: the Poisson's ratio of the prediction test (the bonded-layer K = nu / (1 - nu) inside
#: the elastic range (K_a, K_p) at 20 degrees)
POUR_POISSON_TEST = 0.45
POUR_CHAPTER = "06"
#: overrides of the pour on the plain (non-conforming) mesh
POUR_PLAIN_MESH = ("construction.conforming_mesh=false", "solver.max_step_cuts=1")


def pour_settings() -> dict:
    """The pour study of this build (QUICK or full)."""
    return dict(POUR["quick" if quick() else "full"])


def _pour_runs(settings) -> list:
    """(scene, overrides) of every run of the chapter, for ``settings``."""
    from model.runs import studies

    runs = [studies.pour_run(slope, n, *POUR_MESH) for slope in settings["slopes"] for n in settings["layers"]]
    runs += [studies.pour_run(20.0, settings["filler_layers"], *POUR_MESH, f"construction.filler_stiffness={f:g}")
             for f in settings["fillers"] if f != 1e-4]
    n = settings["explain_layers"]
    elastic_pour = ('effects=["gravity", "construction"]', "construction.mode=layers",
                    f"construction.layers={n}", "construction.steps_per_layer=1")
    runs += [("below-repose", (*POUR_MESH, 'effects=["gravity"]')),
             ("below-repose", (*POUR_MESH, *elastic_pour)),
             ("below-repose", (*POUR_MESH, *elastic_pour, f"material.nu={POUR_POISSON_TEST:g}")),
             studies.pour_run(20.0, n, *POUR_MESH, f"material.nu={POUR_POISSON_TEST:g}")]
    # the cause of the former failures: the same pour at repose on the plain mesh (layers of
    # whole cells by centroid, staircase surfaces), one step cut so that it stops quickly
    runs.append(studies.pour_run(30.0, 5, *POUR_MESH, *POUR_PLAIN_MESH))
    unique = []
    for run_ in runs:
        if run_ not in unique:
            unique.append(run_)
    return unique


BOOK_RUNS.extend((POUR_CHAPTER, scene, extra) for scene, extra in _pour_runs(pour_settings()))


def pour(slope_deg: float, layers: int, *extra: str) -> pathlib.Path:
    """Folder of the pile poured at ``slope_deg`` in ``layers`` layers (registered run)."""
    from model.runs import studies

    scene, overrides_ = studies.pour_run(slope_deg, layers, *POUR_MESH, *extra)
    return run(scene, *overrides_)


def elastic_runs(nu=None) -> dict:
    """Folders of the elastic switch-on and the elastic pour (Poisson's ratio of the
    scene, or ``nu`` for the pour) of the explanation."""
    n = pour_settings()["explain_layers"]
    elastic_pour = ('effects=["gravity", "construction"]', "construction.mode=layers",
                    f"construction.layers={n}", "construction.steps_per_layer=1")
    extra = () if nu is None else (f"material.nu={nu:g}",)
    return {"switch-on": run("below-repose", *POUR_MESH, 'effects=["gravity"]'),
            "poured": run("below-repose", *POUR_MESH, *elastic_pour, *extra)}


def elements_across_layer(folder, layers: int, depth=0.03) -> float:
    """Layer thickness normal to the flank, (H / N) cos(theta), over the median size
    sqrt(2 area) of the cells whose centroid lies in the depth band [0.5, 1.5] x depth
    below the apex (z / H): how many elements a layer is thick in the near-apex window."""
    grid = pile_grid(folder)
    theta = summary(folder)["parameters"]["geometry"]["slope_deg"]
    conn = grid.cell_connectivity.reshape(-1, 3)
    pts = grid.points[conn][..., :2]
    centre = pts.mean(axis=1)
    z = 1.0 - centre[:, 1]
    area = 0.5 * np.abs(np.cross(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0]))
    band = (z > 0.5 * depth) & (z < 1.5 * depth)
    size = float(np.median(np.sqrt(2.0 * area[band])))
    return math.cos(math.radians(theta)) / layers / size


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
