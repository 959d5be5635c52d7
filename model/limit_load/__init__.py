"""General meshes and limit loads (issue 6, item 3).

1. General meshes. :func:`build_problem` takes a gmsh ``.msh`` file with physical groups
   and a mapping ``{boundary group: condition}`` (group given by its dim-1 tag or its
   physical name), condition one of

   * ``'fixed'``      u = 0,
   * ``'roller_x'``   u_x = 0 (u_y free),
   * ``'roller_y'``   u_y = 0 (u_x free),
   * ``'free'``       traction free (also every boundary group the mapping leaves out),
   * ``('traction', name)``  the traction ``loads[name](x, n) -> ufl vector``,

   and builds the plane-strain Mohr-Coulomb :class:`~model.fem.solver.ElastoplasticSolver`.
   Everything is checked before any dolfinx object exists: an unknown condition
   (:class:`UnknownConditionError`), a group missing from the file or a cell group used
   as a boundary (:class:`MissingGroupError`), a traction name without a load or a load
   applied nowhere (:class:`LoadDefinitionError`), no support in x or in y (rigid-body
   translation) or a group named twice (:class:`ProblemDefinitionError`, the base class
   of all of them, itself a ``ValueError``).

2. Ramp to collapse. :func:`ramp_to_collapse` raises the load multiplier (the solver's
   load factor) until equilibrium is lost. Geometric growth (``initial``, ``initial *
   growth``, ...) until a trial fails, then bisection between the last converged and the
   first failed multiplier; every trial is one ``solver.solve(1, target)`` started from
   the last converged state (the solver keeps it on failure, with its own step cuts
   inside the trial). It stops when the bracket ``[lower, upper]`` is narrower than
   ``rtol * upper`` *and* the failure at ``upper`` was attempted from a converged state
   within that tolerance (a failure reached by a long increment is retried from
   closer before it is trusted). ``collapse_load_factor`` is ``lower``, the largest
   multiplier with a converged equilibrium; ``upper`` is a multiplier at which Newton
   failed (after the solver's step cuts) -- numerical evidence that no equilibrium
   exists there, not a proof. A failure that a later trial passes is dropped from the
   bracket (and reported in ``notes``), and growth then resumes with increments capped
   by the longest one that converged. ``upper_confirmed`` and ``notes`` say when the
   upper end is weak (reached by a long increment, or the last converged state still
   stiff: ``stiffness_ratio``, secant over initial stiffness, >= ``STIFF_WARNING``).
   The bracket also depends on Newton's budget (``limit_load_settings``: 30 iterations,
   2 step cuts, no viscoplastic continuation): on the coarse footing (phi = 30) 80
   iterations and 5 cuts move the collapse factor up by 0.25 %.

   Ramping a named load on ponderable soil holds gravity as a dead load when the
   problem was built with that load as its probe (``build_problem(..., live_load=name)``):
   gravity is applied first (main factor 0 -> 1) and the multiplier is the solver's
   probe factor. Otherwise the multiplier scales gravity and every traction together,
   which is refused unless ``proportional=True`` says that is what is wanted.

3. Benchmarks (:func:`vertical_cut`, :func:`strip_footing`, :func:`refinement_study`,
   ``python -m model.limit_load study cut|footing``) on the meshes of
   :mod:`meshes.benchmarks`, with their reference values:

   * vertical cut, associated flow: the stability factor ``gamma H / c`` at collapse;
     :func:`vertical_cut_bounds` gives the planar-wedge upper bound 4 tan(45 + phi/2)
     (6.93 at phi = 30) and the log-spiral (rotational toe mechanism) upper bound,
     minimised here over the spiral's centre: 3.83, 4.58, 5.50, 6.69 for phi = 0, 10,
     20, 30 deg, Chen's (1975) values. Both are upper bounds of the exact value.
   * strip footing on weightless soil: ``Nc = (exp(pi tan phi) tan^2(45 + phi/2) - 1)
     cot phi`` (Prandtl), 30.14 at phi = 30, 2 + pi = 5.14 at phi = 0 (exact for a
     uniform pressure on a weightless Mohr-Coulomb half-space).
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import sys
import time
from collections.abc import Callable, Mapping

import numpy as np
import ufl
from mpi4py import MPI

from model.fem import compat as fc
from model.constitutive.material import MohrCoulomb
from model.fem.solver import DirichletSpec, ElastoplasticSolver, NewtonSettings, ProbeLoad, SolveFailed

CONDITIONS = ("fixed", "roller_x", "roller_y", "free")
#: a bracket whose last converged state keeps this fraction of the initial secant
#: stiffness (or more) is flagged in the notes: no mechanism has formed yet
STIFF_WARNING = 0.1
_COMPONENT = {"fixed": None, "roller_x": 0, "roller_y": 1}

DEAD_LOAD_NOTE = (
    "the main load factor multiplies gravity and every traction; build the problem with "
    "build_problem(..., live_load=name) to hold gravity as a dead load and ramp that load "
    "alone (the solver's probe factor)")


class ProblemDefinitionError(ValueError):
    """The mesh / boundary-condition / load definition cannot make a problem."""


class UnknownConditionError(ProblemDefinitionError):
    """A condition is not one of CONDITIONS or ('traction', name)."""


class MissingGroupError(ProblemDefinitionError):
    """A group of the mapping is not a boundary physical group of the .msh file."""


class LoadDefinitionError(ProblemDefinitionError):
    """A traction names no load, a load is applied nowhere, or a load is not callable."""


class MeshFileError(ProblemDefinitionError):
    """The .msh file is missing or has no cell (dim 2) physical group."""


# ------------------------------------------------------------------------ loads
def pressure(p: float) -> Callable:
    """A normal pressure ``p`` (> 0 pushes into the body): t = -p n."""
    return lambda x, n: -float(p) * n


def uniform_traction(tx: float, ty: float) -> Callable:
    """A constant traction vector (tx, ty)."""
    return lambda x, n: ufl.as_vector([float(tx), float(ty)])


# ------------------------------------------------------------------ mesh groups
def physical_groups(path, comm=MPI.COMM_WORLD) -> list[tuple[int, int, str]]:
    """``[(dim, tag, name)]`` of the physical groups of a gmsh file (read on rank 0 with
    gmsh, in a model of its own; a caller's gmsh session and current model are kept)."""
    from meshes.pile import _gmsh, _temporary_options, gmsh_is_initialized

    path = pathlib.Path(path)
    groups = error = None
    if comm.rank == 0:
        if not path.is_file():
            error = f"mesh file {str(path)!r} does not exist"
        else:
            gmsh = _gmsh()
            owned = not gmsh_is_initialized()
            if owned:
                gmsh.initialize(readConfigFiles=False)
            try:
                with _temporary_options({"General.Terminal": 0}):
                    previous = None if owned else gmsh.model.getCurrent()
                    gmsh.model.add("limit_load_groups")
                    try:
                        gmsh.merge(str(path))
                        groups = [(int(d), int(t), gmsh.model.getPhysicalName(d, t))
                                  for d, t in gmsh.model.getPhysicalGroups()]
                    except Exception as exc:  # unreadable file
                        error = f"cannot read mesh file {str(path)!r}: {exc}"
                    finally:
                        gmsh.model.remove()
                        if previous is not None:
                            gmsh.model.setCurrent(previous)
            finally:
                if owned:
                    gmsh.finalize()
    groups, error = comm.bcast((groups, error), root=0)
    if error:
        raise MeshFileError(error)
    return groups


def _describe(groups, dim):
    found = [f"{t} ({n!r})" if n else str(t) for d, t, n in groups if d == dim]
    return ", ".join(found) if found else "none"


def resolve_conditions(groups, conditions: Mapping, loads: Mapping | None = None) -> dict:
    """Validate the mapping against the file's groups: ``{facet tag: condition}`` for
    every boundary group of the file (unlisted ones 'free'); raises a
    :class:`ProblemDefinitionError` subclass naming the offending entry."""
    loads = {} if loads is None else loads
    if not isinstance(conditions, Mapping):
        raise ProblemDefinitionError("conditions must be a mapping {group: condition}, "
                                     f"got {type(conditions).__name__}")
    if not isinstance(loads, Mapping):
        raise LoadDefinitionError(f"loads must be a mapping {{name: t(x, n)}}, got {type(loads).__name__}")
    if not any(d == 2 for d, _, _ in groups):
        raise MeshFileError("the mesh file has no cell (dim 2) physical group: dolfinx would get no cells")
    facet = {t: n for d, t, n in groups if d == 1}
    by_name = {n: t for t, n in facet.items() if n}
    cell_tags = {t for d, t, _ in groups if d == 2}
    for name, fn in loads.items():
        if not isinstance(name, str) or not callable(fn):
            raise LoadDefinitionError(f"load {name!r}: needs a str name and a callable t(x, n), got {fn!r}")

    resolved, origin = {tag: "free" for tag in facet}, {}
    used_loads = set()
    for key, condition in conditions.items():
        if isinstance(key, str):
            if key not in by_name:
                raise MissingGroupError(f"group {key!r}: no boundary (dim 1) physical group of that name in the "
                                        f"mesh file; boundary groups: {_describe(groups, 1)}")
            tag = by_name[key]
        elif isinstance(key, (int, np.integer)) and not isinstance(key, bool):
            tag = int(key)
            if tag not in facet:
                where = (" (it is a cell group: conditions go on boundary groups)" if tag in cell_tags else "")
                raise MissingGroupError(f"group {tag}: no boundary (dim 1) physical group with this tag in the "
                                        f"mesh file{where}; boundary groups: {_describe(groups, 1)}")
        else:
            raise MissingGroupError(f"group {key!r}: give a physical tag (int) or name (str)")
        if tag in origin:
            raise ProblemDefinitionError(f"group {tag} is given twice (as {origin[tag]!r} and {key!r})")
        origin[tag] = key
        if isinstance(condition, str) and condition in CONDITIONS:
            resolved[tag] = condition
        elif (isinstance(condition, (tuple, list)) and len(condition) == 2 and condition[0] == "traction"
              and isinstance(condition[1], str)):
            if condition[1] not in loads:
                raise LoadDefinitionError(f"group {key!r}: traction {condition[1]!r} is not among the loads "
                                          f"({', '.join(map(repr, loads)) or 'none given'})")
            resolved[tag] = ("traction", condition[1])
            used_loads.add(condition[1])
        else:
            raise UnknownConditionError(f"group {key!r}: unknown condition {condition!r}; use one of "
                                        f"{', '.join(map(repr, CONDITIONS))} or ('traction', name)")
    unused = [n for n in loads if n not in used_loads]
    if unused:
        raise LoadDefinitionError(f"load(s) {', '.join(map(repr, unused))} applied to no group")
    for comp, label in ((0, "u_x"), (1, "u_y")):
        if not any(c in ("fixed", ("roller_x", "roller_y")[comp]) for c in resolved.values() if isinstance(c, str)):
            raise ProblemDefinitionError(f"no 'fixed' or '{('roller_x', 'roller_y')[comp]}' group constrains {label}: "
                                         "the body has a rigid-body translation")
    return resolved


@dataclasses.dataclass
class LimitLoadProblem:
    """A solver built from a mesh file and a condition mapping."""
    solver: ElastoplasticSolver
    domain: object
    cell_tags: object
    facet_tags: object
    path: pathlib.Path
    groups: dict            # facet tag -> physical name
    conditions: dict        # facet tag -> resolved condition
    load_tags: dict         # load name -> facet tags carrying it
    unit_weight: float
    live_load: str | None = None   # the load on the solver's probe factor (gravity dead)


def limit_load_settings(**changes) -> NewtonSettings:
    """Newton settings for collapse searches: no viscoplastic continuation and 2 step
    cuts per trial (the bracketing does the load search; continuation near collapse
    costs hundreds of iterations per failed trial and cannot find what does not
    exist). Keyword arguments override fields."""
    base = dict(viscous_continuation="never", dilatancy_continuation="never", max_step_cuts=2, max_iterations=30)
    base.update(changes)
    return NewtonSettings(**base)


def build_problem(path, conditions: Mapping, material: MohrCoulomb, *, loads: Mapping | None = None,
                  unit_weight: float = 1.0, degree: int = 2, settings: NewtonSettings | None = None,
                  log=None, comm=MPI.COMM_WORLD, live_load: str | None = None,
                  elastic_only: bool = False) -> LimitLoadProblem:
    """The plane-strain Mohr-Coulomb solver of the problem described by a ``.msh`` file
    and a condition mapping (module docstring); validation comes first. ``live_load``:
    a load name put on the solver's probe factor (ramped alone, gravity held)."""
    if not isinstance(material, MohrCoulomb):
        raise ProblemDefinitionError(f"material must be a MohrCoulomb, got {type(material).__name__}")
    if isinstance(unit_weight, bool) or not isinstance(unit_weight, (int, float)) or not math.isfinite(unit_weight) \
            or unit_weight < 0:
        raise ProblemDefinitionError(f"unit_weight must be a finite number >= 0, got {unit_weight!r}")
    if degree not in (1, 2):
        raise ProblemDefinitionError(f"degree must be 1 or 2, got {degree!r}")
    loads = {} if loads is None else loads
    groups = physical_groups(path, comm)
    resolved = resolve_conditions(groups, conditions, loads)
    if unit_weight == 0 and not loads:
        raise LoadDefinitionError("unit_weight = 0 and no traction: there is no load to ramp")
    names = {t: n for d, t, n in groups if d == 1}
    dirichlet = [DirichletSpec(names[t] or f"group_{t}", _COMPONENT[c], facet_tags=(t,))
                 for t, c in sorted(resolved.items()) if c in _COMPONENT]
    load_tags = {name: tuple(t for t, c in sorted(resolved.items()) if c == ("traction", name)) for name in loads}
    if live_load is not None and live_load not in loads:
        raise LoadDefinitionError(f"live_load {live_load!r} is not among the loads ({', '.join(map(repr, loads))})")
    tractions = [(load_tags[name], loads[name]) for name in loads if name != live_load]
    probe = ProbeLoad(tractions=[(load_tags[live_load], loads[live_load])]) if live_load is not None else None
    domain, cell_tags, facet_tags = fc.mesh_from_msh(pathlib.Path(path), comm)
    solver = ElastoplasticSolver(domain, facet_tags, material, dirichlet, unit_weight=float(unit_weight),
                                 degree=degree, settings=settings or limit_load_settings(), log=log,
                                 tractions=tractions, gravity=unit_weight != 0, probe=probe,
                                 elastic_only=elastic_only)
    return LimitLoadProblem(solver, domain, cell_tags, facet_tags, pathlib.Path(path), names, resolved,
                            load_tags, float(unit_weight), live_load)


# -------------------------------------------------------------- displacement
def point_displacement(solver: ElastoplasticSolver, point, component: int) -> Callable[[ElastoplasticSolver], float]:
    """A monitor returning u_component at a mesh vertex ``point`` (same on every rank)."""
    dofs = fc.locate_vertex_dofs(fc.sub_space(solver.V, component), point)
    n_owned = fc.num_owned_dofs(solver.V)
    dofs = np.asarray(dofs)[np.asarray(dofs) < n_owned][:1]
    found = solver.comm.allreduce(len(dofs), op=MPI.SUM)
    if found == 0:
        raise ProblemDefinitionError(f"no mesh vertex at {tuple(point)} to monitor")

    def monitor(s):
        local = float(s.u.x.array[dofs].sum()) if len(dofs) else 0.0
        return s.comm.allreduce(local, op=MPI.SUM) / found
    return monitor


def max_displacement(solver: ElastoplasticSolver) -> float:
    """Largest nodal |u| (default monitor)."""
    u = solver.u.x.array[: fc.num_owned_dofs(solver.V)].reshape(-1, 2)
    local = float(np.max(np.hypot(u[:, 0], u[:, 1]))) if len(u) else 0.0
    return solver.comm.allreduce(local, op=MPI.MAX)


# ------------------------------------------------------------- ramp to collapse
@dataclasses.dataclass
class CollapseResult:
    """Outcome of :func:`ramp_to_collapse` (multipliers are solver load factors).

    collapse_load_factor: the largest multiplier with a converged equilibrium (= bracket[0]).
    bracket: (last converged, first failed) multiplier; upper is inf if nothing failed.
    relative_width: (upper - lower) / upper.
    converged: the bracket met the tolerance with its upper end confirmed.
    upper_confirmed: the failure at upper was attempted from a converged state within
      rtol of it (otherwise it may be a failure of a long increment, not collapse).
    n_solves: solver.solve calls made; newton_iterations: their total Newton iterations.
    history: one dict per trial: target, reached, converged, displacement (monitor at the
      state kept, i.e. the last converged one), iterations, seconds.
    stiffness_ratio: secant d(lambda)/d(u) of the last converged trial over that of the
      first one (-> 0 at a mechanism; about 1 means the response was still elastic).
    """
    load: str
    collapse_load_factor: float
    bracket: tuple
    relative_width: float
    rtol: float
    converged: bool
    upper_confirmed: bool
    n_solves: int
    newton_iterations: int
    history: list
    stiffness_ratio: float
    notes: list
    seconds: float

    def as_dict(self):
        return dataclasses.asdict(self)


def ramp_to_collapse(problem: LimitLoadProblem, load: str = "gravity", *, initial: float = 1.0,
                     growth: float = 1.5, rtol: float = 1e-2, max_solves: int = 40,
                     monitor: Callable | None = None, proportional: bool = False,
                     log: Callable[[str], None] | None = None) -> CollapseResult:
    """Raise the load multiplier until equilibrium is lost (module docstring, item 2).

    ``load``: 'gravity' or a traction name of the problem; the multiplier starts where
    the solver stands (0 for a fresh one). ``monitor(solver) -> float`` gives the
    displacement recorded in the history (default: the largest nodal |u|)."""
    solver = problem.solver
    if load != "gravity" and load not in problem.load_tags:
        raise LoadDefinitionError(f"load {load!r}: not 'gravity' nor one of the problem's tractions "
                                  f"({', '.join(map(repr, problem.load_tags)) or 'none'})")
    if load == "gravity" and problem.unit_weight == 0:
        raise LoadDefinitionError("load 'gravity' with unit_weight = 0: nothing to ramp")
    factor = "probe" if load == problem.live_load and load is not None else "main"
    if factor == "main" and problem.live_load is not None:
        raise LoadDefinitionError(f"load {load!r}: this problem ramps {problem.live_load!r} (its live load)")
    others = [n for n in problem.load_tags if n != load and n != problem.live_load]
    if load != "gravity" and problem.unit_weight and factor == "main":
        others.append("gravity")
    if others and not proportional:
        raise LoadDefinitionError(f"ramping {load!r} also scales {', '.join(map(repr, others))}: {DEAD_LOAD_NOTE}; "
                                  "pass proportional=True to ramp all loads together")
    for name, value, ok in (("initial", initial, initial > 0), ("growth", growth, growth > 1),
                            ("rtol", rtol, 0 < rtol < 1), ("max_solves", max_solves, max_solves >= 1)):
        if not ok:
            raise ValueError(f"{name}={value!r} out of range")
    monitor = monitor or max_displacement
    log = log or (lambda line: None)
    t0 = time.perf_counter()
    if factor == "probe" and solver.reached_load_factor < 1.0:
        solver.solve(1, target=1.0)   # the dead loads first (gravity, other tractions); raises if they fail
        log(f"dead loads applied (load factor {solver.reached_load_factor:.6g}); ramping {load!r}")

    def reached_now():
        return solver.reached_probe_factor if factor == "probe" else solver.reached_load_factor
    lower = float(reached_now())
    failures = []     # (aim, start): Newton failed at aim from the converged state at start
    successes = []    # (reached, start) of the trials that converged
    notes, history = [], []
    u_prev, lam_prev = monitor(solver), lower
    first_secant = last_secant = None
    cap = math.inf    # growth increment cap, set once a failure turned out not to be collapse
    n_solves = iterations = 0
    upper, start, converged = math.inf, None, False

    def bracket_top():
        above = [f for f in failures if f[0] > lower * (1 + 1e-12) + 1e-300]
        if not above:
            return math.inf, None
        aim = min(a for a, _ in above)
        return aim, max(s for a, s in above if a == aim)

    while True:
        upper, start = bracket_top()
        if upper < math.inf and upper - lower <= rtol * upper:
            if upper - start <= rtol * upper:
                converged = True
                break
            target = upper   # narrow only because trials below it converged: confirm from closer
        elif upper < math.inf:
            target = 0.5 * (lower + upper)
        else:
            target = lower + min(lower * (growth - 1.0) if lower > 0 else initial, cap)
        if n_solves >= max_solves:
            notes.append(f"stopped after max_solves={max_solves} solves")
            break
        n_solves += 1
        first_record = len(solver.steps)
        t_trial = time.perf_counter()
        ok = True
        try:
            reached = solver.solve(1, target=target, load=factor)
        except SolveFailed as exc:
            ok, reached = False, exc.load_factor_reached
        records = solver.steps[first_record:]
        state = lower
        for record in records:
            if record.converged:
                state = record.load_factor
            else:
                failures.append((record.load_factor, state))
        if ok:
            successes.append((reached, lower))
        trial_iterations = sum(r.iterations for r in records)
        iterations += trial_iterations
        passed = [(a, s0) for a, s0 in failures if lower < a <= reached]
        if passed:
            notes.append(f"converged at {reached:.6g} above earlier failure(s) at "
                         f"{', '.join(f'{a:.6g}' for a in sorted({a for a, _ in passed}))}: those were Newton "
                         "failures, not collapse")
            # grow again from the longest increment that converged since those failures
            since = min(s0 for _, s0 in passed)
            longest = max((r - s0 for r, s0 in successes if s0 >= since), default=reached - lower)
            cap = growth * longest
        elif ok and cap < math.inf and bracket_top()[0] == math.inf:
            cap *= growth
        displacement = monitor(solver)
        if reached > lam_prev and displacement != u_prev:
            secant = (reached - lam_prev) / abs(displacement - u_prev)
            first_secant = secant if first_secant is None else first_secant
            last_secant = secant
            u_prev, lam_prev = displacement, reached
        lower = max(lower, reached)
        history.append({"target": target, "reached": reached, "converged": ok, "displacement": displacement,
                        "iterations": trial_iterations, "seconds": time.perf_counter() - t_trial})
        log(f"trial {n_solves:2d}: target {target:.6g} {'ok' if ok else 'FAILED'}, reached {reached:.6g}, "
            f"monitor {displacement:.4g}, {trial_iterations} iterations")
    width = (upper - lower) / upper if upper < math.inf else math.inf
    confirmed = upper < math.inf and upper - start <= rtol * upper
    if upper < math.inf and not confirmed:
        notes.append(f"the failure at {upper:.6g} was reached by an increment from {start:.6g}, longer than the "
                     "tolerance: it may be a Newton failure below collapse")
    ratio = (last_secant / first_secant) if first_secant and last_secant else float("nan")
    if upper < math.inf and not ratio < STIFF_WARNING:
        notes.append(f"the last converged state is still stiff (secant stiffness {ratio:.3g} of the initial one): "
                     f"the failure at {upper:.6g} may be Newton giving up before collapse; raise "
                     "max_iterations / max_step_cuts to check")
    return CollapseResult(load, lower, (lower, upper), width, rtol, converged, confirmed, n_solves, iterations,
                          history, ratio, notes, time.perf_counter() - t0)


# ----------------------------------------------------------------- references
def prandtl_nc(friction_deg: float) -> float:
    """Prandtl's bearing capacity factor Nc = (Nq - 1) cot phi, Nq = e^(pi tan phi)
    tan^2(45 + phi/2); 2 + pi at phi = 0."""
    phi = math.radians(friction_deg)
    if phi == 0:
        return 2.0 + math.pi
    nq = math.exp(math.pi * math.tan(phi)) * math.tan(math.pi / 4 + phi / 2) ** 2
    return (nq - 1.0) / math.tan(phi)


def _log_spiral_factor(centre, tan_phi, n=400):
    """gamma H / c of the rigid rotation about ``centre`` (H = 1, toe (0,0), crest (0,1),
    soil x > 0) bounded by the log-spiral r = r_T exp(-(theta - theta_T) tan phi)
    (velocity at angle phi to it, associated flow) from the toe to the ground y = 1;
    inf for an inadmissible centre. Dissipation c omega int r^2 dtheta, gravity work
    gamma omega A (x_G - x_centre), clockwise rotation."""
    xo, yo = centre
    r_t, th_t = math.hypot(xo, yo), math.atan2(-yo, -xo)
    if yo <= 1.0:
        return math.inf
    th = np.linspace(th_t, th_t + math.pi, 4001)
    y = yo + r_t * np.exp(-(th - th_t) * tan_phi) * np.sin(th) - 1.0
    crossing = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if len(crossing) == 0:
        return math.inf
    a, b = th[crossing[0]], th[crossing[0] + 1]
    f = lambda t: yo + r_t * math.exp(-(t - th_t) * tan_phi) * math.sin(t) - 1.0  # noqa: E731
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if f(m) < 0 else (a, m)
    th_b = 0.5 * (a + b)
    th = np.linspace(th_t, th_b, n)
    r = r_t * np.exp(-(th - th_t) * tan_phi)
    xs, ys = xo + r * np.cos(th), yo + r * np.sin(th)
    if xs[-1] <= 0 or np.any(xs < -1e-12) or np.any(ys > 1.0 + 1e-12):
        return math.inf
    px = np.concatenate([[0.0, 0.0], xs[::-1]])
    py = np.concatenate([[0.0, 1.0], ys[::-1]])
    cross = px * np.roll(py, -1) - np.roll(px, -1) * py
    area = 0.5 * cross.sum()
    x_g = ((px + np.roll(px, -1)) * cross).sum() / (6.0 * area)
    work = abs(area) * (x_g - xo)
    span = th_b - th_t
    dissipation = r_t**2 * ((1.0 - math.exp(-2.0 * span * tan_phi)) / (2.0 * tan_phi) if tan_phi > 0 else span)
    return dissipation / work if work > 0 else math.inf


def _nelder_mead(f, x0, step, iterations=400, tol=1e-10):
    simplex = [np.asarray(x0, float)] + [np.asarray(x0, float) + step * e for e in np.eye(len(x0))]
    values = [f(p) for p in simplex]
    for _ in range(iterations):
        order = np.argsort(values)
        simplex, values = [simplex[i] for i in order], [values[i] for i in order]
        if abs(values[-1] - values[0]) <= tol * abs(values[0]):
            break
        centroid = np.mean(simplex[:-1], axis=0)
        reflected = centroid + (centroid - simplex[-1])
        fr = f(reflected)
        if fr < values[0]:
            expanded = centroid + 2 * (centroid - simplex[-1])
            fe = f(expanded)
            simplex[-1], values[-1] = (expanded, fe) if fe < fr else (reflected, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = reflected, fr
        else:
            contracted = centroid + 0.5 * (simplex[-1] - centroid)
            fc_ = f(contracted)
            if fc_ < values[-1]:
                simplex[-1], values[-1] = contracted, fc_
            else:
                simplex = [simplex[0] + 0.5 * (p - simplex[0]) for p in simplex]
                values = [f(p) for p in simplex]
    i = int(np.argmin(values))
    return simplex[i], values[i]


def vertical_cut_bounds(friction_deg: float) -> dict:
    """Upper bounds of the stability factor gamma H_c / c of a vertical cut (associated
    flow, no tension cut-off): 'planar' 4 tan(45 + phi/2) (Culmann wedge) and
    'log_spiral', the rotational toe mechanism minimised over its centre (Chen 1975:
    3.83 at phi = 0, 6.69 at phi = 30), with the optimal centre (x, y) / H."""
    phi = math.radians(friction_deg)
    tan_phi = math.tan(phi)
    best = (None, math.inf)
    for x0 in (-1.5, -0.8, -0.3):
        for y0 in (1.8, 2.5, 3.5):
            point, value = _nelder_mead(lambda p: _log_spiral_factor(p, tan_phi), [x0, y0], 0.2)
            if value < best[1]:
                best = (point, value)
    return {"planar": 4.0 * math.tan(math.pi / 4 + phi / 2), "log_spiral": float(best[1]),
            "log_spiral_centre": tuple(float(v) for v in best[0])}


# ------------------------------------------------------------------ benchmarks
def _material(cohesion, friction_deg, E, nu):
    return MohrCoulomb(E=E, nu=nu, cohesion=cohesion, friction_deg=friction_deg, dilatancy_deg=friction_deg)


def vertical_cut(level: int = 0, *, friction_deg: float = 30.0, cohesion: float = 0.15, E: float = 1000.0,
                 nu: float = 0.3, rtol: float = 1e-2, degree: int = 2, log=None, **mesh_overrides) -> dict:
    """Collapse of the vertical cut of :func:`meshes.benchmarks.vertical_cut_level` under
    gravity (H = 1, gamma = 1 before scaling, associated flow): face and grounds free,
    base fixed, far sides on rollers (u_x = 0); the crest's u_x is monitored. The search
    starts at 0.7 x the log-spiral bound and grows by 1.2 (the reference only sets the
    first trial). Returns the collapse result and the stability factor
    N = lambda gamma H / c with its bracket."""
    from meshes import benchmarks as bm

    spec = bm.vertical_cut_level(level, **mesh_overrides)
    t0 = time.perf_counter()
    problem = build_problem(bm.benchmark_msh_path(spec),
                            {"base": "fixed", "right": "roller_x", "left": "roller_x", "face": "free",
                             "crest": "free", "front": "free"},
                            _material(cohesion, friction_deg, E, nu), unit_weight=1.0, degree=degree)
    estimate = vertical_cut_bounds(friction_deg)["log_spiral"] * cohesion / spec.height
    monitor = point_displacement(problem.solver, (0.0, spec.height), 0)
    result = ramp_to_collapse(problem, "gravity", initial=0.7 * estimate, growth=1.2, rtol=rtol,
                              monitor=monitor, log=log)
    scale = spec.height / cohesion
    return {"benchmark": "vertical_cut", "level": level, "friction_deg": friction_deg,
            "cells": problem.solver.mesh_sizes()["cells"], "dofs": problem.solver.mesh_sizes()["dofs"],
            "value": result.collapse_load_factor * scale,
            "bracket": tuple(b * scale for b in result.bracket), "result": result,
            "seconds": time.perf_counter() - t0}


def strip_footing(level: int = 0, *, friction_deg: float = 30.0, cohesion: float = 1.0, E: float = 1000.0,
                  nu: float = 0.3, rtol: float = 1e-2, degree: int = 2, log=None, **mesh_overrides) -> dict:
    """Collapse of a strip footing (uniform pressure q over the half-width B/2, i.e. a
    flexible smooth footing) on weightless soil, half domain of
    :func:`meshes.benchmarks.strip_footing_level`: axis and far side on rollers
    (u_x = 0), base fixed, surface free; the centre's settlement is monitored; first
    trial 0.7 Nc, growth 1.2. Returns Nc = lambda q / c with its bracket."""
    from meshes import benchmarks as bm

    spec = bm.strip_footing_level(level, friction_deg, **mesh_overrides)
    t0 = time.perf_counter()
    q = cohesion
    problem = build_problem(bm.benchmark_msh_path(spec),
                            {"axis": "roller_x", "side": "roller_x", "base": "fixed",
                             "footing": ("traction", "q"), "surface": "free"},
                            _material(cohesion, friction_deg, E, nu), loads={"q": pressure(q)},
                            unit_weight=0.0, degree=degree)
    monitor = point_displacement(problem.solver, (0.0, spec.depth * spec.width), 1)
    result = ramp_to_collapse(problem, "q", initial=0.7 * prandtl_nc(friction_deg) * cohesion / q, growth=1.2,
                              rtol=rtol, monitor=monitor, log=log)
    scale = q / cohesion
    return {"benchmark": "strip_footing", "level": level, "friction_deg": friction_deg,
            "cells": problem.solver.mesh_sizes()["cells"], "dofs": problem.solver.mesh_sizes()["dofs"],
            "value": result.collapse_load_factor * scale,
            "bracket": tuple(b * scale for b in result.bracket), "result": result,
            "seconds": time.perf_counter() - t0}


def refinement_study(kind: str, levels=(0, 1, 2, 3), friction_deg: float = 30.0, rtol: float = 5e-3,
                     out=sys.stdout) -> list[dict]:
    """Run a benchmark on several mesh levels; print a table (level, cells, value,
    bracket, error vs the reference, time) and return its rows."""
    if kind == "cut":
        reference, label = vertical_cut_bounds(friction_deg)["log_spiral"], "gamma H / c"
        run = vertical_cut
    elif kind == "footing":
        reference, label = prandtl_nc(friction_deg), "Nc"
        run = strip_footing
    else:
        raise ValueError(f"kind must be 'cut' or 'footing', got {kind!r}")
    print(f"# {kind}, phi = psi = {friction_deg:g} deg, reference {label} = {reference:.4f}, "
          f"bracket rtol {rtol:g}", file=out, flush=True)
    print(f"{'level':>5} {'cells':>7} {'dofs':>7} {label:>12} {'bracket':>22} {'rel.err':>8} {'solves':>6} "
          f"{'newton':>6} {'time s':>7}", file=out, flush=True)
    rows = []
    for level in levels:
        row = run(level, friction_deg=friction_deg, rtol=rtol)
        row["reference"] = reference
        row["relative_error"] = row["value"] / reference - 1.0
        r = row["result"]
        print(f"{level:5d} {row['cells']:7d} {row['dofs']:7d} {row['value']:12.4f} "
              f"[{row['bracket'][0]:9.4f}, {row['bracket'][1]:9.4f}] {row['relative_error']:+8.4f} "
              f"{r.n_solves:6d} {r.newton_iterations:6d} {row['seconds']:7.1f}"
              + ("" if r.converged else "  (bracket not converged)"), file=out, flush=True)
        rows.append(row)
    return rows


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m model.limit_load", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    study = sub.add_parser("study", help="refinement study of a benchmark")
    study.add_argument("kind", choices=["cut", "footing"])
    study.add_argument("--phi", type=float, default=30.0, help="friction = dilatancy angle (deg)")
    study.add_argument("--levels", type=int, nargs="+", default=[0, 1, 2, 3])
    study.add_argument("--rtol", type=float, default=5e-3)
    bounds = sub.add_parser("bounds", help="reference values")
    bounds.add_argument("--phi", type=float, default=30.0)
    args = parser.parse_args(argv)
    if args.command == "bounds":
        print({"vertical_cut": vertical_cut_bounds(args.phi), "prandtl_nc": prandtl_nc(args.phi)})
        return 0
    refinement_study(args.kind, tuple(args.levels), args.phi, args.rtol)
    return 0



# ------------------------------------------------------------ as scenes
def benchmark_scene(kind: str, level: int = 0, friction_deg: float = 30.0, rtol: float = 1e-2,
                    cohesion: float | None = None) -> dict:
    """The vertical cut (``kind='cut'``) or the strip footing (``'footing'``) as a
    validated general-mesh scene in ramp-to-collapse mode, with the conditions of
    :func:`vertical_cut` / :func:`strip_footing`; run it with ``model.runs.run.run_scene`` or
    ``model.runs.cache.cached_scene_run``. ``summary["collapse_load_factor"]`` times
    ``H / c`` (cut) or ``q / c`` (footing, q = c) is the benchmark's factor."""
    from meshes import benchmarks as bm

    from model.scenes.schema import validate
    if kind == "cut":
        c = 0.15 if cohesion is None else cohesion
        path = bm.benchmark_msh_path(bm.vertical_cut_level(level))
        data = {"effects": ["gravity", "plasticity"],
                "boundaries": {"base": "fixed", "right": "roller_x", "left": "roller_x"},
                "loading": {"mode": "ramp-to-collapse", "collapse_load": "gravity", "collapse_rtol": rtol,
                            "initial_factor": 0.7 * vertical_cut_bounds(friction_deg)["log_spiral"] * c}}
    elif kind == "footing":
        c = 1.0 if cohesion is None else cohesion
        path = bm.benchmark_msh_path(bm.strip_footing_level(level, friction_deg))
        data = {"effects": ["plasticity"],
                "boundaries": {"axis": "roller_x", "side": "roller_x", "base": "fixed",
                               "footing": "traction:q"},
                "loads": {"q": {"pressure": c}},
                "loading": {"mode": "ramp-to-collapse", "collapse_load": "q", "collapse_rtol": rtol,
                            "initial_factor": 0.7 * prandtl_nc(friction_deg)}}
    else:
        raise ValueError(f"kind must be 'cut' or 'footing', got {kind!r}")
    data.update({"name": f"{kind}-level{level}", "domain": {"msh": str(path)},
                 "material": {"cohesion": c, "friction_deg": friction_deg, "dilatancy_deg": friction_deg},
                 "outputs": {"fields": False, "stress_qp": False, "wedge": False}})
    return validate(data)
