"""Incremental elastoplastic solver of a 2D body: the facade over the rooms of ``model.fem``.

Plane strain, small strain, tension positive, FE frame x horizontal, y up. For the main
load factor lambda (gravity and dead tractions) and the probe factor mu (a second load,
ramped on a converged main state), the residual is

    R(u; v) = int sigma(eps(u)) : eps(v) dx - lambda F_main(v) - mu F_probe(v) - f_fixed . v,

the stress at each quadrature point coming from the constitutive update of the elastic
trial state sigma_trial = sigma_n + C : (eps(u) - eps_n), and the Jacobian the consistent
tangent J(u; du, v) = int eps(v) : D : eps(du) dx.

The rooms, each importable alone (dependencies point down this list):

* ``timing``: named dolfinx timers, per-solver :class:`Timings`, :class:`Counters`;
* ``quadrature``: strains gathered at, stresses and tangents scattered to, the points;
* ``update``: constitutive-update variants and the explicit :class:`UpdateMode`;
* ``state``: the converged :class:`MaterialState` (commit) and the trial state;
* ``problem``: forms, loads (:class:`ProbeLoad`), supports (:class:`DirichletSpec`),
  prescribed plate displacements (:class:`PrescribedDisplacement`), assembly and reactions;
* ``linear``: the KSP of each Newton iteration;
* ``newton``: :class:`NewtonSettings`, :class:`NewtonResult`, the line search and the loop;
* ``snes``: the same Newton through PETSc SNES (``settings.nonlinear_solver = "snes"``);
* ``continuation``: viscous and dilatancy continuations, functions of explicit state;
* ``stepping``: load stepping, step cuts, :class:`SolveFailed`, the first-yield jump;
* ``construction``, ``stored_state``: layers, and states saved and loaded by position.

:class:`ElastoplasticSolver` owns one of each and implements the ``newton.NonlinearSystem``
protocol the Newton loop and the continuations work on. A failed solve keeps the last
converged state (``SolveFailed``).
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from petsc4py import PETSc
from mpi4py import MPI

from model.constitutive.material import APEX, MohrCoulomb
import model.fem.compat as fc
import model.fem.construction as construction
import model.fem.continuation as continuation
import model.fem.stepping as stepping
import model.fem.stored_state as stored_state
from model.fem.construction import SOFT_FILLER
from model.fem.factor_reuse import ReuseSettings
from model.fem.linear import LinearSolver
from model.fem.newton import LINE_SEARCHES, NewtonResult, NewtonSettings, backtracking_line_search, newton
from model.fem.problem import DirichletSpec, DiscreteProblem, Loads, PrescribedDisplacement, ProbeLoad
from model.fem.quadrature import QuadratureFields, quadrature_degree_for
from model.fem.snes import SnesNewton
from model.fem.state import MaterialState, TrialState
from model.fem.stepping import SolveFailed, StepRecord
from model.fem.timing import Counters, Timings, timed
from model.fem.update import (UpdateMode, partly_placed, plastic_stress, plastic_tangent, potential_divergence,
                              trial_stress)

__all__ = ["ElastoplasticSolver", "NewtonSettings", "NewtonResult", "DirichletSpec", "ProbeLoad",
           "PrescribedDisplacement", "SolveFailed",
           "StepRecord", "UpdateMode", "quadrature_degree_for", "SOFT_FILLER"]


def linear_solver_for(kind: str, symmetric: bool) -> str:
    """The linear solver a problem uses for the scene's ``kind``: "mumps-reuse" (FGMRES on
    reused, possibly block low-rank, factors) only for a symmetric tangent (psi = phi), the
    case it was measured on; a non-symmetric one (psi < phi) factorises every iteration
    ("mumps"), because with reused factors the dilatancy continuation of chapter 7's
    psi = 0 piles below repose stopped where full factorisations converge. Other kinds
    are used as named."""
    return "mumps" if kind == "mumps-reuse" and not symmetric else kind


class ElastoplasticSolver:
    """Incremental Mohr-Coulomb solve of a 2D body (plane strain, tension positive).

    ``solve(steps, target)`` ramps the main factor (``gravity=True``: body force
    (0, -unit_weight); and the ``tractions`` ``[(facet tags, t(x, n) -> ufl vector)]``);
    ``solve(..., load="probe")`` ramps the probe factor of the :class:`ProbeLoad` with the
    main factor held. A support can be released at a converged state
    (:meth:`release_support`). ``elastic_only`` skips the return map (D = C). Only the
    terms a problem has are compiled and assembled; ``counters`` records what was computed.

    Lower-level public steps (for studies that drive Newton themselves): :meth:`newton`,
    :meth:`viscous_continuation`, :meth:`dilatancy_continuation`, :meth:`commit`,
    :meth:`restore`, :meth:`constitutive_update`, :meth:`assemble_residual`,
    :meth:`assemble_jacobian`."""

    def __init__(self, domain, facet_tags, material: MohrCoulomb, dirichlet: list[DirichletSpec],
                 unit_weight: float = 1.0, degree: int = 2, settings: NewtonSettings | None = None,
                 log: Callable[[str], None] | None = None, elastic_only: bool = False,
                 tractions: list | None = None, gravity: bool = True, probe: ProbeLoad | None = None,
                 construction: bool = False, filler_stiffness: float = None):
        gravity = bool(gravity) and unit_weight != 0.0
        probe = probe if probe else None
        if construction and (probe is not None or not gravity):
            raise ValueError("construction uses the probe factor for the layer being placed: no probe, and gravity on")
        if not gravity and not tractions and probe is None:
            raise ValueError("no load: gravity is off and there are no tractions and no probe")
        self.domain, self.comm = domain, domain.comm
        self._material = material
        self.settings = settings or NewtonSettings()
        self.degree, self.elastic_only = degree, elastic_only
        self.log = log or (lambda line: None)
        self.timings, self.counters = Timings(), Counters()
        self.steps: list[StepRecord] = []
        self.line_search_steps: list[float] = []
        self.commits: list[dict] = []   # after each commit: load factors, plastic fraction and points
        self.jacobian_states: list[dict] = []   # per Jacobian assembly (assemble_jacobian)
        self._last_types = None
        self.construction = bool(construction)
        self.filler_stiffness = SOFT_FILLER if filler_stiffness is None else float(filler_stiffness)
        # c = 0 under gravity alone: the solution is homogeneous of degree 1 in the load
        self.homogeneous = material.cohesion == 0.0 and not tractions and gravity
        self.reached_load_factor = self.reached_probe_factor = 0.0
        self.first_yield_load_factor = None

        self.V = fc.displacement_space(domain, degree)
        self.u = fc.new_function(self.V, "displacement")
        self.fields = QuadratureFields(domain, self.u, degree)
        self.stiffness = material.elastic_stiffness()
        self.compliance = material.elastic_compliance()
        self._owned_weights = None   # integration weights of the owned points (potential_change)
        self.jacobian_shift = 0.0    # mu: the Jacobian is J + mu K_e (Levenberg-Marquardt; the residual is exact)
        self._elastic_jacobian = None
        self.state_n = MaterialState.unloaded(self.fields.shape, self.stiffness, placed=not self.construction)
        self.u_saved = self.u.x.array.copy()     # displacement of the converged state
        self.trial = TrialState.converged(self.state_n)
        self.fields.scatter(self.state_n.stress, self.state_n.tangent)
        loads = Loads(unit_weight=float(unit_weight) if gravity else 0.0, tractions=tuple(tractions or ()),
                      probe=probe, construction=self.construction)
        self.problem = DiscreteProblem(domain, facet_tags, self.V, self.u, self.fields, dirichlet, loads,
                                       degree, self.timings, self.counters)
        # (the tangent is symmetric for associated flow, psi = phi: C, the consistent
        # tangent, the filler, the apex stiffness and the Duvaut-Lions blend all are)
        symmetric = material.dilatancy_deg == material.friction_deg
        self.linear = LinearSolver(self.comm, self.problem.A, linear_solver_for(self.settings.linear_solver, symmetric),
                                   null_pivots=self.construction, timings=self.timings,
                                   symmetric=symmetric,
                                   reuse=ReuseSettings(max_krylov=self.settings.reuse_max_krylov,
                                                       refactor_after=self.settings.reuse_refactor_after,
                                                       blr_tolerance=self.settings.blr_tolerance))
        self._snes_driver, self._snes_key = None, None

    # ----------------------------------------------------- problem, by its old names
    gravity = property(lambda self: self.problem.loads.gravity)
    unit_weight = property(lambda self: self.problem.unit_weight)
    probe = property(lambda self: self.problem.probe)
    load_factor = property(lambda self: self.problem.load_factor)
    probe_factor = property(lambda self: self.problem.probe_factor)
    A = property(lambda self: self.problem.A)
    b = property(lambda self: self.problem.b)
    du = property(lambda self: self.problem.du)
    bcs = property(lambda self: self.problem.bcs)
    dirichlet_dofs = property(lambda self: self.problem.dirichlet_dofs)
    residual_terms = property(lambda self: self.problem.residual_terms)
    fixed_nodal_load = property(lambda self: self.problem.fixed_nodal_load)
    external_unit_norm = property(lambda self: self.problem.external_unit_norm)
    ksp = property(lambda self: self.linear.ksp)
    quadrature_degree = property(lambda self: self.fields.degree)
    n_points = property(lambda self: self.fields.n_points)
    points = property(lambda self: self.fields.points)
    point_weights = property(lambda self: self.fields.point_weights)
    cells = property(lambda self: self.fields.cells)
    # the converged state (tension positive), (cells, points, ...)
    stress_n = property(lambda self: self.state_n.stress)
    strain_n = property(lambda self: self.state_n.strain)
    tangent_n = property(lambda self: self.state_n.tangent)
    plastic_n = property(lambda self: self.state_n.plastic)
    plastic_strain = property(lambda self: self.state_n.plastic_strain)
    plastic_strain_eq = property(lambda self: self.state_n.plastic_strain_eq)
    placed = property(lambda self: self.state_n.placed)

    @property
    def material(self) -> MohrCoulomb:
        """The material of the problem (its inviscid law is :meth:`mode`)."""
        return self._material

    def change_material(self, material: MohrCoulomb) -> None:
        """The problem changes to ``material`` from now on (e.g. a lower cohesion on a
        cohesion-reduction path); the converged state is kept, so the next Newton attempt
        (``newton(..., restart=False)``) solves the new problem from it. The elastic
        constants must stay (the trial stresses of the converged state are built with C), and
        so must the flow rule's symmetry (psi = phi or not: the linear solver may factorise
        the tangent as symmetric): ValueError otherwise."""
        if not np.array_equal(material.elastic_stiffness(), self.stiffness):
            raise ValueError(f"change_material: E and nu must stay ({self._material.E}, {self._material.nu}), "
                             f"got ({material.E}, {material.nu})")
        if (material.dilatancy_deg == material.friction_deg) != self.linear.symmetric:
            raise ValueError("change_material: associated (psi = phi) or not must stay "
                             f"(psi {self._material.dilatancy_deg} -> {material.dilatancy_deg}, "
                             f"phi {self._material.friction_deg} -> {material.friction_deg})")
        self._material = material

    def hold_reached(self, load: str, value: float) -> None:
        """Declare the factor of ``load`` applied and converged at ``value`` without a
        solve (a layered pour holds the main factor, the placed material's weight, at 1
        from the start: nothing is placed yet, so the state is in equilibrium)."""
        self.problem.factor(load).value = value
        if load == "main":
            self.reached_load_factor = value
        else:
            self.reached_probe_factor = value

    def mode(self, settings: NewtonSettings | None = None) -> UpdateMode:
        """The update mode of the problem itself: the inviscid law of ``material``, with
        ``settings.apex_jacobian_stiffness`` C in the Jacobian at apex points when
        ``settings.apex_tangent`` is "always" (default settings: ``self.settings``; the
        stress and so the residual stay exact)."""
        s = settings or self.settings
        return UpdateMode(self.material, apex_jacobian_stiffness=s.apex_jacobian_stiffness
                          if s.apex_tangent == "always" else 0.0)

    # ----------------------------------------------- the Newton system (protocol)
    def set_factor(self, load: str, value: float) -> None:
        self.problem.factor(load).value = value

    def external_norm(self) -> float:
        """||F_ext|| at the current factors: lambda F_main + mu F_probe + f_fixed."""
        return self.problem.external_norm()

    def start_from_converged(self) -> None:
        """The iterate's stress and tangent are the converged ones (u = u_n)."""
        self.trial = TrialState.converged(self.state_n)
        self.fields.scatter(self.state_n.stress, self.state_n.tangent)

    def constitutive_update(self, tangent: bool = True) -> None:
        """:meth:`update` in the problem's own mode."""
        self.update(self.mode(), tangent)

    def update(self, mode: UpdateMode, tangent: bool = True) -> None:
        """Trial stress from the current displacement, the update of ``mode``, scatter to
        quadrature. ``tangent=False`` (line-search trials): the stress only; the tangent
        is completed (:meth:`complete_tangent`) when a Jacobian is assembled or the state
        committed, so a rejected trial never pays for it."""
        state = self.state_n
        with timed("constitutive_update_calls", self.timings, "constitutive_update"):
            strain = self.fields.strain()
            trial = trial_stress(state.stress, strain, state.strain, self.stiffness)
            if self.construction and not state.placed.all():
                stress, tan, result, n = partly_placed(mode, trial, strain, state.stress, state.strain,
                                                       state.placed, self.stiffness, self.filler_stiffness,
                                                       self.elastic_only)
                self.counters.return_map_points += n
                self.counters.tangent_points += n
                self.trial = TrialState(strain, stress, tan, result, mode)
                self.fields.scatter(stress, tan)
            elif self.elastic_only:
                tan = np.broadcast_to(self.stiffness, trial.shape + (4,))
                self.trial = TrialState(strain, trial, tan, None, mode)
                self.fields.scatter(trial, tan)
            else:
                self.counters.return_map_points += trial.shape[0] * trial.shape[1]
                stress, result = plastic_stress(mode, trial, tangent)
                self.trial = TrialState(strain, stress, None, result, mode)
                self.fields.scatter(stress=stress)
        if tangent:
            self.complete_tangent()

    def complete_tangent(self) -> None:
        """The tangent of the current trial state, if its update left it out."""
        trial = self.trial
        if trial.tangent is not None:
            return
        with timed("tangent_completion", self.timings, "constitutive_update"):
            shape = trial.stress.shape[:2]
            trial.tangent = plastic_tangent(trial.mode, trial.result, shape, self.stiffness)
            self.counters.tangent_points += shape[0] * shape[1]
            self.fields.scatter(tangent=trial.tangent)

    def assemble_residual(self) -> float:
        """R(u) into ``b`` (Dirichlet rows zero); returns ||R||."""
        return self.problem.assemble_residual()

    def assemble_jacobian(self) -> None:
        """J into ``A`` from the tangent of the current state (completed first). Appends
        to ``jacobian_states`` what the state of this Jacobian is: owned points whose
        return type (elastic, plane, edge, apex) differs from that of the previous
        Jacobian's state (None for the first), and owned points at the cone's apex."""
        self.complete_tangent()
        self._record_jacobian_state()
        self.problem.assemble_jacobian()
        if self.jacobian_shift:
            self.problem.A.axpy(self.jacobian_shift, self.elastic_matrix(),
                                structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)

    def elastic_matrix(self):
        """K_e (the tangent C at every point; identity rows at the supports of its first
        use: a support released later keeps its identity row here), assembled once; ``A``
        is left holding the Jacobian of the current state."""
        if self._elastic_jacobian is None:
            self.complete_tangent()
            self.fields.scatter(tangent=np.broadcast_to(self.stiffness, self.fields.shape + (4, 4)))
            self.problem.assemble_jacobian()
            self._elastic_jacobian = self.problem.A.copy()
            self.fields.scatter(tangent=self.trial.tangent)
            self.problem.assemble_jacobian()
        return self._elastic_jacobian

    def assembled_tangent(self):
        """``A`` assembled from the current state's tangent (no Levenberg-Marquardt shift,
        not recorded in ``jacobian_states``): the matrix ``model.fem.spectrum`` reads."""
        self.complete_tangent()
        self.problem.assemble_jacobian()
        return self.problem.A

    def _record_jacobian_state(self) -> None:
        result = self.trial.result
        if result is None:   # (elastic or partly placed problems: not recorded)
            return
        n_owned = fc.num_owned_cells(self.domain)
        types = np.asarray(result.return_type).reshape(self.fields.shape)[:n_owned]
        changed = None if self._last_types is None or self._last_types.shape != types.shape else \
            self.comm.allreduce(int(np.count_nonzero(types != self._last_types)))
        self._last_types = types.copy()
        self.jacobian_states.append({"changed": changed,
                                     "apex": self.comm.allreduce(int(np.count_nonzero(types == APEX)))})

    def solve_linear(self, exact: bool = False) -> bool:
        """du = -J^-1 R (from ``A`` and ``b`` as assembled); False when it failed.
        ``exact``: to full accuracy whatever the linear solver (``linear.LinearSolver.solve``)."""
        self.problem.b.scale(-1.0)
        self.counters.linear_solves += 1
        return self.linear.solve(self.problem.A, self.problem.b, self.problem.du, exact=exact)

    def potential_point(self):
        """The current iterate's trial stress x, its projection P(x) on the yield cone and
        the plastic share g of the incremental potential (``update.potential_divergence``),
        over the owned points, or None where the update derives from no potential (elastic
        problems, psi < phi). In a partly placed body (a pour) the filler's points, linear
        elastic with s C, have x = sqrt(s) sigma_trial and P(x) = x: their divergence is
        then s/2 <h, h> = 1/2 s de : C : de, the filler's own strain energy of the change."""
        trial = self.trial
        mode = trial.mode or self.mode()
        if self.elastic_only or mode.material.dilatancy_deg != mode.material.friction_deg:
            return None
        n_owned = fc.num_owned_cells(self.domain)
        x = trial_stress(self.state_n.stress, trial.strain, self.state_n.strain, self.stiffness)[:n_owned]
        if trial.result is None:   # (the converged state itself: its stress is on or inside the cone)
            returned = mode.material.return_map(x.reshape(-1, 4), tangent=False).stress.reshape(x.shape)
        else:
            returned = trial.result.stress.reshape(self.fields.shape + (4,))[:n_owned]
        if self.construction and not self.state_n.placed.all():
            soft = ~self.state_n.placed[:n_owned]
            x = np.array(x)
            x[soft] *= np.sqrt(self.filler_stiffness)
            returned = np.array(returned)
            returned[soft] = x[soft]
        beta = mode.viscous_ratio
        return x, returned, 1.0 if beta is None else beta / (1.0 + beta)

    def potential_change(self, start) -> float:
        """Pi(u) - Pi(u0) - R(u0) . (u - u0) for the iterate u0 of ``start``
        (:meth:`potential_point`), u the current one: the integral of
        ``update.potential_divergence`` with the forms' quadrature (owned cells, summed over
        ranks). The external load is fixed, so it cancels."""
        x0, p0, share = start
        x1, p1, _ = self.potential_point()
        if self._owned_weights is None:
            self._owned_weights = self.fields.weights(self.cells[:fc.num_owned_cells(self.domain)])
        local = float(np.sum(self._owned_weights * potential_divergence(x0, p0, x1, p1, self.compliance, share)))
        return self.comm.allreduce(local, op=MPI.SUM)

    def step(self, alpha: float) -> None:
        """u += alpha du (ghosts updated)."""
        self.u.vector.axpy(alpha, self.problem.du)
        fc.update_ghosts(self.u)

    # ---------------------------------------------------------- Newton and steps
    def newton(self, load_factor: float, load: str = "main", restart: bool = True, rtol: float | None = None,
               max_iterations: int | None = None, stall: int = 0, mode: UpdateMode | None = None,
               settings: NewtonSettings | None = None) -> NewtonResult:
        """Newton at the fixed factor ``load_factor`` of ``load`` (``newton.newton``), in
        ``mode`` (default: the inviscid law of ``material``), under ``settings`` (default:
        the solver's own, ``self.settings``, which this call does not change); nothing is
        committed."""
        s = settings or self.settings
        attempt = dict(restart=restart, rtol=rtol, max_iterations=max_iterations, stall=stall,
                       line_search=self.line_search(s), alphas=self.line_search_steps)
        if s.nonlinear_solver == "snes":
            return self._snes(s).solve(load, load_factor, mode or self.mode(s), s, **attempt)
        return newton(self, load, load_factor, mode or self.mode(s), s, **attempt)

    def _snes(self, settings: NewtonSettings) -> SnesNewton:
        """The SNES of ``settings`` (built at first use, rebuilt when the linear solver or
        the PETSc options change)."""
        key = (settings.linear_solver, tuple(sorted(settings.petsc_options.items())))
        if self._snes_key != key:
            if self._snes_driver is not None:
                self._snes_driver.destroy()
            self._snes_driver = SnesNewton(self, self.comm, self.problem.A, self.problem.b, key[0], self.construction,
                                           settings.petsc_options, self.timings, self.counters)
            self._snes_key = key
        return self._snes_driver

    def line_search(self, settings: NewtonSettings | None = None):
        """The line search of ``settings.line_search`` (default: ``self.settings``); the merit
        search (R . d of a convex potential) only for associated flow (psi = phi),
        backtracking on ||R|| otherwise."""
        s = settings or self.settings
        associated = self.material.dilatancy_deg == self.material.friction_deg
        if s.line_search in ("merit", "energy") and associated and not self.elastic_only:
            return LINE_SEARCHES[s.line_search]
        return backtracking_line_search

    def viscous_continuation(self, load_factor: float, load: str = "main",
                             settings: NewtonSettings | None = None) -> NewtonResult:
        """The Duvaut-Lions continuation at a fixed factor, from the converged state, under
        ``settings`` (default: ``self.settings``)."""
        return continuation.viscous_continuation(self, load, load_factor, self.material, settings or self.settings,
                                                 self.log)

    def dilatancy_continuation(self, load_factor: float, load: str = "main",
                               settings: NewtonSettings | None = None) -> NewtonResult:
        """The continuation in psi from phi down at a fixed factor, from the converged
        state, under ``settings`` (default: ``self.settings``)."""
        return continuation.dilatancy_continuation(self, load, load_factor, self.material, settings or self.settings,
                                                   self.log)

    def commit(self) -> None:
        """Accept the current iterate as the converged state (displacement included)."""
        with timed("commit"):
            self.complete_tangent()
            self.state_n.commit(self.trial)
            self.u_saved[:] = self.u.x.array
        n_owned = fc.num_owned_cells(self.domain)
        self.commits.append({"load_factor": float(self.load_factor.value),
                             "probe_factor": float(self.probe_factor.value),
                             "plastic_fraction": self.global_mean(self.plastic_n),
                             "plastic_points": self.comm.allreduce(int(np.count_nonzero(self.plastic_n[:n_owned])))})

    def mark_converged(self) -> None:
        """The current displacement is the converged one (the state arrays are unchanged)."""
        self.u_saved = self.u.x.array.copy()

    def restore(self) -> None:
        """Back to the last converged state: displacement, stress, tangent, and both load
        factors at their reached values."""
        self.u.x.array[:] = self.u_saved
        self.load_factor.value = self.reached_load_factor
        self.probe_factor.value = self.reached_probe_factor
        self.start_from_converged()

    def solve(self, steps: int, target: float = 1.0, progress: bool = False, load: str = "main",
              settings: NewtonSettings | None = None) -> float:
        """Ramp the factor of ``load`` to ``target`` in ``steps`` increments, cutting failing
        ones (``stepping.ramp``), under ``settings``: the Newton settings of this ramp
        (default: the solver's own, ``self.settings``; a phase with its own, e.g. an
        experiment after gravity, passes them here and the solver's stay as built).
        Returns the reached factor; raises ``SolveFailed``."""
        return stepping.ramp(self, steps, target, progress, load, settings=settings or self.settings)

    # ------------------------------------------------------------- construction
    def start_layer(self, layer_mask: np.ndarray) -> int:
        """Place the material at ``layer_mask`` (cells, points) (``construction.start_layer``)."""
        return construction.start_layer(self, layer_mask)

    def finish_layer(self) -> None:
        """The placed layer's weight joins the placed weight (``construction.finish_layer``)."""
        construction.finish_layer(self)

    # ------------------------------------------------------------ prescribed state
    def set_stress_state(self, stress_of_x: Callable[[np.ndarray], np.ndarray]) -> None:
        """Prescribe the converged stress at every quadrature point (owned and ghost
        cells) from a function of the coordinates (M,2) -> (M,4), tension positive."""
        x = self.fields.coordinates().reshape(-1, 2)
        self.state_n.stress = stress_of_x(x).reshape(self.state_n.stress.shape)
        self.restore()

    def residual_norm(self, load_factor: float) -> tuple[float, float]:
        """(||R||, ||F_ext||) for the current stress state at ``load_factor`` (Dirichlet
        rows zeroed): a discrete equilibrium check of a prescribed stress field."""
        self.load_factor.value = load_factor
        return self.assemble_residual(), self.external_norm()

    def state(self) -> dict | None:
        """The converged state on rank 0, independent of the partition (``stored_state``)."""
        return stored_state.gather(self)

    def load_state(self, data: dict) -> None:
        """Start from a stored converged state; ValueError when the mesh does not match."""
        stored_state.scatter_to(self, data)

    # -------------------------------------------------------- reactions, loads
    def base_reaction(self, base_dofs_y) -> float:
        """Vertical force the supports at ``base_dofs_y`` exert on the body (upward
        positive): the residual without supports summed there; it equals the weight only
        if the free-dof residual vanishes, so it checks the converged state."""
        return self.problem.reaction_sum(base_dofs_y)

    def reaction(self, name: str) -> np.ndarray:
        """[Fx, Fy] the prescribed-displacement plate ``name`` exerts on the body (FE frame)."""
        return self.problem.reaction(name)

    def external_force_y(self) -> float:
        """Sum of the vertical external nodal forces at the current factors (y up)."""
        return self.problem.external_force_y()

    def release_support(self, name: str, component: int | None = None) -> np.ndarray:
        """Replace the support ``name`` by its reaction held as a nodal load
        (``DiscreteProblem.release_support``); returns that reaction [Fx, Fy]."""
        force = self.problem.release_support(name, component)
        self.log(f"support {name!r} released: reaction ({force[0]:.6g}, {force[1]:.6g}) held as a nodal load")
        return force

    def weight(self) -> float:
        """Total weight rho g |Omega| at the current load factor."""
        return float(self.load_factor.value) * self.unit_weight * self.problem.area()

    # ---------------------------------------------------------------- diagnostics
    def global_mean(self, values) -> float:
        """Mean over the owned cells' points of a (cells, points) array, all ranks."""
        n_owned = fc.num_owned_cells(self.domain)
        owned = np.asarray(values[:n_owned], dtype=float)
        total = self.comm.allreduce(owned.sum(), op=MPI.SUM)
        count = self.comm.allreduce(owned.size, op=MPI.SUM)
        return total / max(count, 1)


    def quadrature_points(self) -> np.ndarray:
        """Coordinates (cells, points, 2) of every local quadrature point."""
        return self.fields.coordinates()

    def quadrature_data(self) -> dict:
        """Owned quadrature points: coordinates (N,2), stress (N,4), plastic (N,), weight
        (N,) = reference weight * |det J|, equivalent plastic strain (N,), placed (N,): material
        present (False only at points of a pour's layers not yet placed). Tension positive."""
        n_owned = fc.num_owned_cells(self.domain)
        cells = self.fields.cells[:n_owned]
        return {
            "x": self.fields.coordinates(cells).reshape(-1, 2),
            "stress": self.stress_n[:n_owned].reshape(-1, 4),
            "plastic": self.plastic_n[:n_owned].reshape(-1),
            "weight": self.fields.weights(cells).reshape(-1),
            "plastic_strain_eq": self.plastic_strain_eq[:n_owned].reshape(-1),
            "placed": self.state_n.placed[:n_owned].reshape(-1),
        }

    def mesh_sizes(self) -> dict:
        n_cells = self.comm.allreduce(fc.num_owned_cells(self.domain), op=MPI.SUM)
        n_dofs = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        return {"cells": int(n_cells), "dofs": int(n_dofs), "quadrature_points": int(n_cells * self.n_points),
                "displacement_degree": self.degree, "quadrature_degree": self.quadrature_degree}
