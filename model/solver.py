"""Incremental elastoplastic solver: gravity in load steps, Newton with the consistent tangent.

Weak form (plane strain, small strain, tension positive), for the load factor lambda:

    R(u; v) = int_Omega sigma(eps(u)) : eps(v) dx - lambda int_Omega b . v dx = 0   for all v,

with b = (0, -rho g) the body force per unit volume (gravity points along -y). The stress
at each quadrature point comes from the return map of the material law (``material.py``)
applied to the elastic trial state of the current load step,

    sigma_trial = sigma_n + C : (eps(u) - eps_n),

and the Jacobian is the consistent (algorithmic) tangent D = d sigma / d eps:

    J(u; du, v) = int_Omega eps(v) : D : eps(du) dx.

Stresses and tangents live in quadrature spaces; the finite-element side only gathers
strains at the quadrature points and scatters stresses and tangents back (the constitutive
update is pure numpy and knows nothing of dolfinx). Newton is a petsc4py loop: residual
and Jacobian assembled by dolfinx, MUMPS LU by default. Convergence is declared on the
residual actually reached, ``||R|| <= atol + rtol * ||F_ext||``, never on a solver flag.
A load step that fails (no convergence in ``max_iterations``, a non-finite residual or a
growing residual) is cut in half and retried from the last converged state, up to
``max_step_cuts`` times; if it still fails, the solver stops, keeps the last converged
state and raises ``SolveFailed`` saying where.

Non-associated flow (psi < phi). The perfectly plastic main-plane tangent is then not
elliptic: its acoustic tensor has a negative determinant in some direction (phi = 30:
-0.036 of the elastic value at psi = 0, -0.023 at psi = 5, -0.007 at psi = 15; exactly 0
for psi = phi). At the converged below-repose states on the default mesh the Jacobian has
eigenvalues, relative to the elastic stiffness (J v = lambda K v), with negative real parts
for psi = 0 and 5 (none for psi = 15 or 30), the smallest |lambda| about 1e-3. The
converged states have no apex and no edge returns (all main plane): the apex return is not
the cause. Plain Newton from the unloaded state stalls with a short line-search step while
a few dozen quadrature points on the elastic-plastic boundary, inside the pile, flip between
elastic and plastic from one iteration to the next. Cure, in order, for a failing step:
(1) the first attempt is abandoned once it stalls (``stall_iterations``); (2) dilatancy
continuation: the same step solved for psi = phi (associated: Newton converges), then for
decreasing psi, each solution the initial guess of the next (``_dilatancy_continuation``);
(3) the Duvaut-Lions viscoplastic continuation. Both continuations only build the initial
guess: the accepted state solves the inviscid problem for the target psi to full
tolerance, so it does not depend on the path (tests/test_non_associated.py). Measured
below repose: psi = 0 converges on 6.6k cells, psi = 5 on 19.4k cells (199 iterations);
the psi path ends at a larger psi the finer the mesh (psi = 0 stops at 2.9 deg on 13.5k
cells, 4.7 deg on 19.4k, near 12.4 deg on 26k in an exploratory run) and the viscous path stalls from
beta = 100 on at 26k cells; see the book, chapter 6.

Vector conventions (see ``material.py``): stress [sxx, syy, szz, sxy]; strain
[exx, eyy, ezz, exy] with tensor shear; plane strain, so ezz = 0 from the displacement.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import time
from typing import Callable

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from . import fem_compat as fc
from .material import APEX, ELASTIC, MohrCoulomb, equivalent_plastic_strain


class SolveFailed(RuntimeError):
    """Newton failed even after the allowed step cuts; the last converged state is kept."""

    def __init__(self, message, load_factor_reached, residual_stalled_at):
        super().__init__(message)
        self.load_factor_reached = load_factor_reached
        self.residual_stalled_at = residual_stalled_at


@dataclasses.dataclass
class NewtonSettings:
    rtol: float = 1e-10          # relative to ||F_ext|| at the current load factor
    atol: float = 1e-13
    max_iterations: int = 40
    max_step_cuts: int = 6
    linear_solver: str = "mumps"  # mumps | petsc-lu | gmres-gamg
    line_search_max: int = 8      # backtracking halvings per Newton iteration (0: plain Newton)
    # viscoplastic continuation: "on-failure" (retry a failed step), "always", or "never"
    viscous_continuation: str = "on-failure"
    viscous_schedule: tuple = (1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6)
    inviscid_attempt_from: float = 1e3   # from this beta on, try the inviscid problem after each stage
    inviscid_attempt_iterations: int = 15
    continuation_rtol: float = 1e-6
    # a continuation stage (and, for psi < phi, the first Newton attempt) whose residual has
    # not halved over this many iterations is abandoned: with non-associated flow Newton
    # can cycle for ever between a few points on the elastic-plastic boundary
    stall_iterations: int = 10         # 0: never abandon early
    # dilatancy continuation (psi < phi only): "on-failure" (before the viscous one), "always"
    # (instead of a first plain Newton attempt) or "never".
    # The step is solved for psi = dilatancy_start (None: phi, associated), then psi is
    # lowered to the target in steps of at most dilatancy_step degrees (halved on failure,
    # down to dilatancy_min_step); each converged psi is the initial guess of the next
    dilatancy_continuation: str = "on-failure"
    dilatancy_start: float | None = None
    dilatancy_step: float = 5.0
    dilatancy_min_step: float = 0.5
    # stiffness (fraction of C) given in the Jacobian, never in the residual, to points
    # returned to the apex during the dilatancy continuation (their exact tangent is 0, which makes the
    # tangent of a cell with all its points there singular)
    apex_jacobian_stiffness: float = 1e-3


@dataclasses.dataclass
class StepRecord:
    """One attempted load step: the load factor aimed at and the Newton history."""
    load_factor: float
    iterations: int
    residual_norms: list
    converged: bool
    reason: str = ""
    stages: list = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Timings:
    assembly: float = 0.0
    linear_solve: float = 0.0
    constitutive_update: float = 0.0
    total: float = 0.0

    def as_dict(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass
class DirichletSpec:
    """Homogeneous displacement condition named ``name``: ``component`` 0 (x), 1 (y) or
    None (both) on the facets tagged ``facet_tags``, or at the single geometric ``point``."""
    name: str
    component: int | None
    facet_tags: tuple = ()
    point: tuple | None = None


def _strain4(u):
    """[exx, eyy, ezz=0, exy] (tensor shear) of a 2D displacement, plane strain."""
    e = ufl.sym(ufl.grad(u))
    return ufl.as_vector([e[0, 0], e[1, 1], 0.0, e[0, 1]])


def _virtual_strain4(v):
    """Work-conjugate of the stress vector: sigma : eps(v) = s . [exx, eyy, 0, 2 exy]."""
    e = ufl.sym(ufl.grad(v))
    return ufl.as_vector([e[0, 0], e[1, 1], 0.0, 2.0 * e[0, 1]])


def quadrature_degree_for(displacement_degree: int) -> int:
    """Degree of the rule for strains of degree p-1 and the stiffness (3 points for P2)."""
    return max(1, 2 * (displacement_degree - 1))


class ElastoplasticSolver:
    """Incremental Mohr-Coulomb solve of a 2D body under gravity (load factor in [0, 1]).

    ``dirichlet``: homogeneous supports (``DirichletSpec``); ``tractions``: optional
    ``[(facet tags, t(x, n) -> ufl vector)]`` surface loads, scaled by the load factor with
    gravity; ``elastic_only`` skips the return map (linear elasticity, D = C)."""

    def __init__(self, domain, facet_tags, material: MohrCoulomb, dirichlet: list[DirichletSpec],
                 unit_weight: float = 1.0, degree: int = 2, settings: NewtonSettings | None = None,
                 log: Callable[[str], None] | None = None, elastic_only: bool = False,
                 tractions: list | None = None):
        self.domain = domain
        self.comm = domain.comm
        self.material = material
        self.settings = settings or NewtonSettings()
        self.degree = degree
        self.elastic_only = elastic_only
        self.log = log or (lambda line: None)
        self.timings = Timings()
        self.steps: list[StepRecord] = []
        self.line_search_steps: list[float] = []
        self.viscous_ratio = None  # Duvaut-Lions beta during continuation (None: inviscid)
        self._apex_jacobian = 0.0  # apex-point Jacobian stiffness during a continuation
        # c = 0 under gravity alone: the solution is homogeneous of degree 1 in the load
        self.homogeneous = material.cohesion == 0.0 and not tractions
        self.reached_load_factor = 0.0

        self.V = fc.displacement_space(domain, degree)
        self.u = fc.new_function(self.V, "displacement")
        self.quadrature_degree = quadrature_degree_for(degree)
        self.W_stress = fc.quadrature_space(domain, self.quadrature_degree, 4)
        self.W_tangent = fc.quadrature_space(domain, self.quadrature_degree, 16)
        self.stress_function = fc.new_function(self.W_stress, "stress")
        self.tangent_function = fc.new_function(self.W_tangent, "tangent")
        self.points, self.point_weights = fc.quadrature_rule(domain, self.quadrature_degree)
        self.n_points = len(self.point_weights)
        self.cells = np.arange(fc.num_local_cells(domain), dtype=np.int32)
        self.cell_dofs_stress = fc.quadrature_cell_dofs(self.W_stress)
        self.cell_dofs_tangent = fc.quadrature_cell_dofs(self.W_tangent)
        self.strain_expression = fc.expression(_strain4(self.u), self.points)

        shape = (len(self.cells), self.n_points, 4)
        self.stiffness = material.elastic_stiffness()
        self.stress_n = np.zeros(shape)           # converged stress
        self.strain_n = np.zeros(shape)           # converged total strain
        self.plastic_strain = np.zeros(shape)     # accumulated plastic strain
        self.plastic_strain_eq = np.zeros(shape[:2])
        self.plastic_n = np.zeros(shape[:2], dtype=bool)
        self.tangent_n = np.broadcast_to(self.stiffness, shape + (4,)).copy()
        self.u_saved = self.u.x.array.copy()     # displacement of the converged state
        self._result = None
        self._scatter(self.stress_n, self.tangent_n)

        dx = fc.measure_dx(domain, self.quadrature_degree)
        v = ufl.TestFunction(self.V)
        du = ufl.TrialFunction(self.V)
        self.load_factor = fc.Constant(domain, PETSc.ScalarType(0.0))
        self.unit_weight = float(unit_weight)
        body_force = ufl.as_vector([0.0, -self.unit_weight])
        tangent = ufl.as_matrix([[self.tangent_function[4 * i + j] for j in range(4)] for i in range(4)])
        internal = ufl.dot(self.stress_function, _virtual_strain4(v)) * dx
        external = ufl.dot(body_force, v) * dx
        # surface tractions t(x) on tagged facets, scaled by the load factor like gravity
        if tractions:
            ds = fc.measure_ds(domain, facet_tags, quadrature_degree=2 * degree + 2)
            x, normal = ufl.SpatialCoordinate(domain), ufl.FacetNormal(domain)
            for tags, traction in tractions:
                for tag in tags:
                    external = external + ufl.dot(traction(x, normal), v) * ds(int(tag))
        self.form_residual = fc.compile_form(internal - self.load_factor * external)
        self.form_internal = fc.compile_form(internal)
        self.form_external_unit = fc.compile_form(external)
        self.form_jacobian = fc.compile_form(ufl.dot(_virtual_strain4(v), ufl.dot(tangent, _strain4(du))) * dx)
        self.form_area = fc.compile_form(1.0 * dx)

        self.bcs = self._make_bcs(dirichlet, facet_tags)
        self.A = fc.create_matrix(self.form_jacobian)
        self.b = fc.create_vector(self.form_residual)
        self.du = self.A.createVecRight()
        self.ksp = self._make_ksp()
        self.external_unit = fc.create_vector(self.form_residual)
        fc.assemble_residual_into(self.external_unit, self.form_external_unit, self.form_jacobian, self.bcs)
        self.external_unit_norm = self.external_unit.norm()

    # ------------------------------------------------------------------ set-up
    def _make_bcs(self, dirichlet, facet_tags):
        bcs = []
        self.dirichlet_dofs = []
        for spec in dirichlet:
            components = [0, 1] if spec.component is None else [spec.component]
            for comp in components:
                sub = fc.sub_space(self.V, comp)
                if spec.point is not None:
                    dofs = fc.locate_vertex_dofs(sub, spec.point)
                else:
                    facets = fc.facets_with_tags(facet_tags, spec.facet_tags)
                    dofs = fc.locate_facet_dofs(sub, facets)
                bcs.append(fc.dirichlet_bc_zero(sub, dofs))
                self.dirichlet_dofs.append((comp, spec, dofs))
        return bcs

    def _make_ksp(self):
        ksp = PETSc.KSP().create(self.comm)
        ksp.setOperators(self.A)
        pc = ksp.getPC()
        kind = self.settings.linear_solver
        if kind in ("mumps", "petsc-lu"):
            ksp.setType("preonly")
            pc.setType("lu")
            if kind == "mumps":
                pc.setFactorSolverType("mumps")
        elif kind == "gmres-gamg":
            # the non-associated tangent is non-symmetric: GMRES, never CG
            ksp.setType("gmres")
            ksp.setTolerances(rtol=1e-12, atol=1e-30, max_it=2000)
            pc.setType("gamg")
        else:
            raise ValueError(f"unknown linear solver {kind!r}")
        return ksp

    # --------------------------------------------------------- constitutive side
    def _scatter(self, stress, tangent):
        fc.set_quadrature_values(self.stress_function, self.cell_dofs_stress, stress)
        fc.set_quadrature_values(self.tangent_function, self.cell_dofs_tangent, tangent.reshape(stress.shape[:2] + (16,)))

    def _current_strain(self):
        values = fc.eval_expression(self.strain_expression, self.cells)
        return values.reshape(len(self.cells), self.n_points, 4)

    def constitutive_update(self):
        """Trial stress from the current displacement, return map, scatter to quadrature."""
        t0 = time.perf_counter()
        strain = self._current_strain()
        trial = self.stress_n + (strain - self.strain_n) @ self.stiffness.T
        shape = trial.shape
        if self.elastic_only:
            stress, tangent = trial, np.broadcast_to(self.stiffness, shape + (4,))
            self._result = None
        else:
            result = self.material.return_map(trial.reshape(-1, 4))
            stress = result.stress.reshape(shape)
            tangent = result.tangent.reshape(shape + (4,))
            self._result = result
            if self._apex_jacobian:
                apex = (result.return_type == APEX).reshape(shape[:2])
                if apex.any():  # search direction only: the stress (residual) is untouched
                    tangent = np.array(tangent)
                    tangent[apex] = self._apex_jacobian * self.stiffness
            if self.viscous_ratio is not None:
                # Duvaut-Lions: sigma = (sigma_trial + beta sigma_inviscid) / (1 + beta)
                beta = self.viscous_ratio
                stress = (trial + beta * stress) / (1.0 + beta)
                tangent = (self.stiffness + beta * tangent) / (1.0 + beta)
        self._strain, self._stress, self._tangent = strain, stress, tangent
        self._scatter(stress, tangent)
        self.timings.constitutive_update += time.perf_counter() - t0

    # -------------------------------------------------------------------- Newton
    def _assemble_residual(self):
        t0 = time.perf_counter()
        fc.assemble_residual_into(self.b, self.form_residual, self.form_jacobian, self.bcs)
        self.timings.assembly += time.perf_counter() - t0
        return self.b.norm()

    def _assemble_jacobian(self):
        t0 = time.perf_counter()
        fc.assemble_matrix_into(self.A, self.form_jacobian, self.bcs)
        self.timings.assembly += time.perf_counter() - t0

    def _solve_linear(self):
        t0 = time.perf_counter()
        self.b.scale(-1.0)
        self.ksp.setOperators(self.A)
        try:
            self.ksp.solve(self.b, self.du)
        except PETSc.Error:  # e.g. MUMPS on a singular tangent (a mechanism): a failed iteration
            # a failed factorisation leaves the PC in an error state: start a fresh one
            self.ksp.destroy()
            self.ksp = self._make_ksp()
            self.timings.linear_solve += time.perf_counter() - t0
            return False
        self.timings.linear_solve += time.perf_counter() - t0
        return self.ksp.getConvergedReason() > 0 and np.all(np.isfinite(self.du.array_r))

    def _newton(self, load_factor, restart=True, rtol=None, stall=0):
        """Newton iterations at a fixed load factor, from the last converged state
        (``restart``) or from the current displacement (continuation stages). ``stall`` > 0:
        stop when the residual has not halved over that many iterations."""
        s = self.settings
        rtol = s.rtol if rtol is None else rtol
        self.load_factor.value = load_factor
        reference = abs(load_factor) * self.external_unit_norm
        if restart:
            # iteration 0: u = u_n, so stress = stress_n; reuse the last converged tangent
            self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
            self._result = None
            self._scatter(self.stress_n, self.tangent_n)
        else:
            self.constitutive_update()
        norm = self._assemble_residual()
        norms = [norm]
        for iteration in range(s.max_iterations + 1):
            if not math.isfinite(norm):
                return False, iteration, norms, "non-finite residual"
            if norm <= s.atol + rtol * reference:
                return True, iteration, norms, "converged"
            if iteration == s.max_iterations:
                break
            if iteration >= 6 and norm > 1e3 * min(norms):
                return False, iteration, norms, "residual diverging"
            if stall and iteration >= stall and norm > 0.5 * norms[-1 - stall]:
                return False, iteration, norms, f"stalled (residual not halved in {stall} iterations)"
            self._assemble_jacobian()
            if not self._solve_linear():
                return False, iteration, norms, "linear solve failed (singular or ill-conditioned tangent)"
            norm = self._line_search(norm)
            norms.append(norm)
        return False, s.max_iterations, norms, f"no convergence in {s.max_iterations} iterations"

    def _line_search(self, norm_before):
        """Apply u += alpha du and return the new residual norm (residual assembled, stress
        and tangent scattered for the accepted step).

        Backtracking on ||R||: alpha = 1, 1/2, ... (at most ``line_search_max`` halvings)
        until ||R|| <= (1 - 1e-4 alpha) ||R_before||. Full Newton steps on the non-smooth
        Mohr-Coulomb surface can cycle between elastic and plastic states; a step that
        does not reduce the residual is shortened. Near the solution alpha = 1 is always
        accepted, so quadratic convergence is kept."""
        alpha, taken = 1.0, 0.0
        for _ in range(self.settings.line_search_max + 1):
            self.u.vector.axpy(alpha - taken, self.du)
            fc.update_ghosts(self.u)
            taken = alpha
            self.constitutive_update()
            norm = self._assemble_residual()
            if math.isfinite(norm) and norm <= (1 - 1e-4 * alpha) * norm_before:
                break
            alpha *= 0.5
        # (a quadratic-interpolation backtracking was tried: on the default at-repose pile it
        # took 75 Newton iterations against 26 for plain halving; the surface is too kinked)
        self.line_search_steps.append(taken)
        return norm

    def _continuation(self, aim):
        """Duvaut-Lions viscoplastic continuation at a fixed load factor.

        sigma = (sigma_trial + beta R(sigma_trial)) / (1 + beta), tangent
        (C + beta D) / (1 + beta): beta = 0 is elastic, beta -> infinity the inviscid
        return R. Each stage with a larger beta starts from the previous stage's
        displacement, solved to a loose tolerance; the last stage is the inviscid problem
        (beta = None) to the full tolerance, so the accepted solution does not depend on
        the regularisation: it is only a path to a good starting point for Newton."""
        stages, total = [], 0
        ok, norms, reason = False, [], ""

        def stage(beta, restart, rtol, max_iterations, stall=0):
            nonlocal total
            self.viscous_ratio = beta
            saved = self.settings.max_iterations
            self.settings.max_iterations = max_iterations
            try:
                result = self._newton(aim, restart=restart, rtol=rtol, stall=stall)
            finally:
                self.settings.max_iterations = saved
                self.viscous_ratio = None
            ok, iterations, norms, reason = result
            total += iterations
            stages.append({"beta": beta, "iterations": iterations, "residual_norms": [float(n) for n in norms],
                           "converged": ok})
            self.log(f"    beta {'inf' if beta is None else f'{beta:g}':>6}: {iterations:2d} iterations, "
                     f"|R| {norms[-1]:.3e} ({reason})")
            return result

        s = self.settings
        for k, beta in enumerate(s.viscous_schedule):
            # (no stall test here: a regularised stage that converges slowly is still the
            # path; on the default below-repose mesh, psi = 0, beta = 1e5 needed 25 iterations)
            stage(beta, restart=(k == 0), rtol=s.continuation_rtol, max_iterations=s.max_iterations)
            if beta >= s.inviscid_attempt_from:
                u_stage = self.u.x.array.copy()
                ok, _, norms, reason = stage(None, restart=False, rtol=None, max_iterations=s.inviscid_attempt_iterations,
                                             stall=s.stall_iterations)
                if ok:
                    return ok, total, norms, reason, stages
                self.u.x.array[:] = u_stage  # back to the regularised solution, raise beta
        ok, _, norms, reason = stage(None, restart=False, rtol=None, max_iterations=s.max_iterations,
                                     stall=s.stall_iterations)
        return ok, total, norms, reason, stages

    def _dilatancy_continuation(self, aim):
        """Continuation in the dilatancy angle at a fixed load factor (psi < phi).

        Why: with psi < phi the perfectly plastic tangent is not elliptic (the acoustic
        tensor of a main-plane return has a negative determinant in some direction; for
        phi = 30: -0.036 of the elastic one at psi = 0, -0.023 at psi = 5, -0.007 at
        psi = 15, 0 for psi = phi). On the discrete level the Jacobian at the solution then
        has eigenvalues (relative to the elastic stiffness) with negative real parts, and
        Newton from the unloaded state cycles between a few quadrature points on the
        elastic-plastic boundary. The associated problem (psi = phi) is the derivative of a
        convex potential and Newton converges from anywhere; its solution, and then each
        converged psi, is a good initial guess for a slightly smaller psi.

        The initial guess is all that changes: every stage is the inviscid step problem for
        its psi solved to the full tolerance, and only the last one (the target psi) is
        accepted, so the result does not depend on the path. Points that a stage returns
        to the apex get ``apex_jacobian_stiffness * C`` in the Jacobian (their exact
        tangent is 0 and makes the matrix singular); the residual is exact."""
        s = self.settings
        target = self.material
        start = target.friction_deg if s.dilatancy_start is None else float(s.dilatancy_start)
        start = min(max(start, target.dilatancy_deg), target.friction_deg)
        stages, total = [], 0
        psi_done, u_done = None, None
        psi_aim, step = start, s.dilatancy_step
        ok, norms, reason = False, [], ""
        self._apex_jacobian = s.apex_jacobian_stiffness
        try:
            while True:
                self.material = dataclasses.replace(target, dilatancy_deg=psi_aim)
                ok, iterations, norms, reason = self._newton(aim, restart=psi_done is None, stall=s.stall_iterations)
                total += iterations
                stages.append({"dilatancy_deg": psi_aim, "iterations": iterations, "converged": ok,
                               "residual_norms": [float(n) for n in norms]})
                self.log(f"    psi {psi_aim:7.3f}: {iterations:2d} iterations, |R| {norms[-1]:.3e} ({reason})")
                if ok:
                    psi_done, u_done = psi_aim, self.u.x.array.copy()
                    if psi_done <= target.dilatancy_deg:
                        break
                    step = min(1.5 * step, s.dilatancy_step)  # (doubling re-tried failed steps)
                else:
                    if psi_done is None:
                        reason = f"dilatancy continuation: no convergence at the start psi = {psi_aim:g} ({reason})"
                        break
                    step *= 0.5
                    if step < s.dilatancy_min_step:
                        reason = (f"dilatancy continuation stopped at psi = {psi_done:g} (no convergence at "
                                  f"psi = {psi_aim:g} with the smallest step; {reason})")
                        self.u.x.array[:] = u_done
                        break
                    self.u.x.array[:] = u_done
                psi_aim = max(target.dilatancy_deg, psi_done - step)
        finally:
            self.material = target
            self._apex_jacobian = 0.0
        return ok, total, norms, reason, stages

    def _commit(self):
        if self._result is not None:
            dp = self._result.plastic_strain_increment.reshape(self.stress_n.shape)
            self.plastic_strain += dp
            self.plastic_strain_eq = equivalent_plastic_strain(
                self.plastic_strain.reshape(-1, 4)).reshape(self.plastic_strain_eq.shape)
            self.plastic_n = (self._result.return_type != ELASTIC).reshape(self.plastic_n.shape)
        self.strain_n = np.array(self._strain)
        self.stress_n = np.array(self._stress)
        self.tangent_n = np.array(self._tangent)
        self.u_saved[:] = self.u.x.array

    def _restore(self, load_factor):
        """Back to the last converged state (displacement, stress, tangent, load)."""
        self.u.x.array[:] = self.u_saved
        self.load_factor.value = load_factor
        self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
        self._scatter(self.stress_n, self.tangent_n)

    def solve(self, steps: int, target: float = 1.0, progress: bool = False):
        """Ramp the load factor from its current value to ``target`` in ``steps`` equal
        increments, cutting a failing increment in half (up to ``max_step_cuts`` times).

        Returns the reached load factor; raises ``SolveFailed`` (state kept at the last
        converged load factor) when an increment cannot be completed."""
        t_start = time.perf_counter()
        self.u_saved = self.u.x.array.copy()
        reached = self.reached_load_factor
        nominal = (target - reached) / steps
        increment = nominal
        cuts = 0
        step_number = 0
        while reached < target - 1e-14 * max(1.0, abs(target)):
            aim = min(target, reached + increment)
            direct = self.settings.viscous_continuation == "always"
            non_associated = (not self.elastic_only
                              and self.material.dilatancy_deg < self.material.friction_deg)
            dilatancy_first = non_associated and self.settings.dilatancy_continuation == "always"
            if direct or dilatancy_first:
                ok, iterations, norms, reason = False, 0, [], "continuation requested"
            else:
                # non-associated flow: a cycling first attempt is abandoned early
                ok, iterations, norms, reason = self._newton(
                    aim, stall=self.settings.stall_iterations if non_associated else 0)
            record = StepRecord(aim, iterations, [float(n) for n in norms], ok, reason)
            rounds = 0
            while (not ok and self.homogeneous and not direct and rounds < self.settings.max_step_cuts
                   and reason.startswith("no convergence") and norms[-1] < 0.5 * norms[0]):
                # homogeneous problem: a smaller increment is the same problem scaled, so a
                # step cut cannot help; Newton continues from where it stopped while it progresses
                rounds += 1
                self.log(f"  load factor {aim:.6f}: {record.iterations} iterations, |R| {norms[-1]:.3e}; "
                         "homogeneous problem: Newton continues")
                ok, more, more_norms, reason = self._newton(aim, restart=False)
                norms = record.residual_norms + [float(n) for n in more_norms[1:]]
                record = StepRecord(aim, record.iterations + more, norms, ok, reason)
            if (not ok and not direct and non_associated
                    and self.settings.dilatancy_continuation in ("on-failure", "always")):
                self.log(f"  load factor {aim:.6f}: Newton: {reason}; dilatancy continuation "
                         f"from psi = {self.material.friction_deg if self.settings.dilatancy_start is None else self.settings.dilatancy_start:g}")
                self._restore(reached)
                ok, more, norms, reason, stages = self._dilatancy_continuation(aim)
                record = StepRecord(aim, record.iterations + more, [float(n) for n in norms], ok, reason,
                                    stages=[{"first_attempt": record.residual_norms}] + stages)
            if not ok and self.settings.viscous_continuation in ("on-failure", "always"):
                if not direct:
                    self.log(f"  load factor {aim:.6f}: Newton failed ({reason}); viscoplastic continuation")
                self._restore(reached)
                ok, iterations, norms, reason, stages = self._continuation(aim)
                record = StepRecord(aim, record.iterations + iterations, [float(n) for n in norms], ok,
                                    reason, stages=(record.stages or [{"first_attempt": record.residual_norms}]) + stages)
            self.steps.append(record)
            iterations, norms = record.iterations, record.residual_norms
            if ok:
                step_number += 1
                self._commit()
                reached = aim
                self.reached_load_factor = reached
                line = (f"step {step_number:3d}  load factor {aim:.6f}  iterations {iterations:2d}  "
                        f"|R| {norms[0]:.3e} -> {norms[-1]:.3e}  plastic qp {self._global_mean(self.plastic_n):.3f}")
                self.log(line)
                if progress and self.comm.rank == 0:
                    done = (reached - 0.0) / max(target, 1e-300)
                    elapsed = time.perf_counter() - t_start
                    bar = "#" * int(30 * done)
                    print(f"\r[{bar:<30}] {100 * done:5.1f}%  {elapsed:7.1f} s", end="", file=sys.stderr, flush=True)
                if cuts and increment < nominal:
                    increment = min(nominal, 2 * increment)
            else:
                self._restore(reached)
                cuts += 1
                self.log(f"step cut: load factor {aim:.6f} failed after {iterations} iterations ({reason}); "
                         f"|R| {norms[-1]:.3e}")
                # c = 0 under gravity alone, first step from the unloaded state: a smaller
                # increment is the same problem scaled (homogeneous of degree 1), so a step
                # cut replays the same failure; stop now with the reason
                replay = self.homogeneous and reached == 0.0
                if cuts > self.settings.max_step_cuts or replay:
                    self.timings.total += time.perf_counter() - t_start
                    if progress and self.comm.rank == 0:
                        print(file=sys.stderr)
                    why = ("; c = 0 and gravity only: a smaller first step is the same problem scaled, "
                           "so step cuts cannot help" if replay else "")
                    raise SolveFailed(
                        f"Newton failed at load factor {aim:.6g} ({reason}) after {cuts - 1} step cuts; "
                        f"last converged load factor {reached:.6g}{why}", reached, float(norms[-1]))
                increment /= 2
        if progress and self.comm.rank == 0:
            print(file=sys.stderr)
        self.timings.total += time.perf_counter() - t_start
        return reached

    def set_stress_state(self, stress_of_x: Callable[[np.ndarray], np.ndarray]) -> None:
        """Prescribe the converged stress at every quadrature point (owned and ghost
        cells) from a function of the coordinates (M,2) -> (M,4), tension positive."""
        x_expr = fc.expression(ufl.SpatialCoordinate(self.domain), self.points)
        x = fc.eval_expression(x_expr, self.cells).reshape(-1, 2)
        self.stress_n = stress_of_x(x).reshape(self.stress_n.shape)
        self._restore(float(self.load_factor.value))

    def residual_norm(self, load_factor: float) -> tuple[float, float]:
        """(||R||, ||F_ext||) for the current stress state at ``load_factor`` (Dirichlet
        rows zeroed): a discrete equilibrium check of a prescribed stress field."""
        self.load_factor.value = load_factor
        return self._assemble_residual(), abs(load_factor) * self.external_unit_norm

    # ---------------------------------------------------------------- diagnostics
    def _global_mean(self, values):
        n_owned = fc.num_owned_cells(self.domain)
        owned = np.asarray(values[:n_owned], dtype=float)
        total = self.comm.allreduce(owned.sum(), op=MPI.SUM)
        count = self.comm.allreduce(owned.size, op=MPI.SUM)
        return total / max(count, 1)

    def quadrature_data(self):
        """Owned quadrature points: coordinates (N,2), stress (N,4), plastic (N,), weight
        (N,) = reference weight * |det J|, equivalent plastic strain (N,). Tension positive."""
        n_owned = fc.num_owned_cells(self.domain)
        cells = self.cells[:n_owned]
        x_expr = fc.expression(ufl.SpatialCoordinate(self.domain), self.points)
        detj_expr = fc.expression(abs(ufl.JacobianDeterminant(self.domain)), self.points)
        x = fc.eval_expression(x_expr, cells).reshape(-1, 2)
        detj = fc.eval_expression(detj_expr, cells).reshape(n_owned, self.n_points)
        weight = (detj * self.point_weights[None, :]).reshape(-1)
        return {
            "x": x,
            "stress": self.stress_n[:n_owned].reshape(-1, 4),
            "plastic": self.plastic_n[:n_owned].reshape(-1),
            "weight": weight,
            "plastic_strain_eq": self.plastic_strain_eq[:n_owned].reshape(-1),
        }

    def base_reaction(self, base_dofs_y) -> float:
        """Vertical force the supports exert on the body (upward positive).

        At a constrained dof, equilibrium reads F_int = lambda F_ext + reaction, so the
        reaction is the residual R = F_int - lambda F_ext assembled without boundary
        conditions, summed over the supported y-dofs. It equals the weight only if the
        free-dof residual vanishes, so it checks the converged state."""
        b = fc.assemble_plain_vector(self.form_internal)
        ext = fc.assemble_plain_vector(self.form_external_unit)
        b.axpy(-float(self.load_factor.value), ext)
        n_owned = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        local = b.array_r
        dofs = np.asarray(base_dofs_y)
        dofs = dofs[dofs < n_owned]
        return self.comm.allreduce(float(local[dofs].sum()), op=MPI.SUM)

    def weight(self) -> float:
        """Total weight rho g |Omega| at the current load factor."""
        return float(self.load_factor.value) * self.unit_weight * fc.assemble_scalar(self.form_area, self.comm)

    def mesh_sizes(self):
        n_cells = self.comm.allreduce(fc.num_owned_cells(self.domain), op=MPI.SUM)
        n_dofs = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        return {"cells": int(n_cells), "dofs": int(n_dofs), "quadrature_points": int(n_cells * self.n_points),
                "displacement_degree": self.degree, "quadrature_degree": self.quadrature_degree}
