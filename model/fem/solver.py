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
(1) the first attempt is abandoned once it stalls (``stall_iterations``); (2) the
Duvaut-Lions viscoplastic continuation (``_continuation``): beta raised geometrically,
each stage started from the last converged one, a failed stage retried with a smaller
growth factor; (3) the dilatancy continuation: the same step solved for psi = phi
(associated: Newton converges), then for decreasing psi, each solution the initial guess
of the next (``_dilatancy_continuation``). Both continuations only build the initial
guess: the accepted state solves the inviscid problem for the target psi to full
tolerance. The regularised tangent (C + beta D)/(1 + beta) itself stops being elliptic at
beta_c of about 25 for psi = 0 (``ellipticity.py``; it depends a little on the stress
state), so past beta_c the stages are as hard as
the inviscid problem; the discretisation keeps them solvable up to a beta that falls
with the mesh size. On 6.6k cells the inviscid psi = 0 solution reached by different
paths is the same to 1e-12 (tests/test_non_associated.py); on 13.5k cells two paths end
at two different converged solutions, 0.3 % apart in L2 (1.6 % at worst): the
non-elliptic discrete problem no longer has a unique solution. Measurements in the book,
chapter 7.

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

from model.fem import compat as fc
from model.constitutive.material import APEX, ELASTIC, MohrCoulomb, ReturnResult, equivalent_plastic_strain

#: stiffness of material not yet placed (layer-by-layer construction), relative to C
SOFT_FILLER = 1e-4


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
    # beta from viscous_schedule[0] to viscous_schedule[-1], times viscous_growth per stage
    # (square-rooted after a failed stage, down to viscous_min_growth)
    viscous_schedule: tuple = (1.0, 1e6)
    viscous_growth: float = 10.0
    viscous_min_growth: float = 1.3
    inviscid_attempt_from: float = 1e3   # from this beta on, try the inviscid problem after each stage
    inviscid_attempt_iterations: int = 15
    continuation_rtol: float = 1e-6
    # c > 0, from the unloaded state: go straight to the first-yield load factor, computed
    # from one linear elastic solve (no purely elastic load steps)
    jump_to_first_yield: bool = True
    # a continuation stage (and, for psi < phi, the first Newton attempt) whose residual has
    # not halved over this many iterations is abandoned: with non-associated flow Newton
    # can cycle for ever between a few points on the elastic-plastic boundary
    stall_iterations: int = 10         # 0: never abandon early
    # dilatancy continuation (psi < phi only): "on-failure" (after the viscous one), "always"
    # (instead of a first plain Newton attempt, before any viscous one) or "never".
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

    def __post_init__(self):
        # (a factor <= 1 would repeat the same beta for ever)
        if not (self.viscous_growth > 1.0 and self.viscous_min_growth > 1.0):
            raise ValueError(f"viscous_growth ({self.viscous_growth}) and viscous_min_growth "
                             f"({self.viscous_min_growth}) must be > 1")
        if not (len(self.viscous_schedule) >= 1 and 0 < self.viscous_schedule[0] <= self.viscous_schedule[-1]):
            raise ValueError(f"viscous_schedule must run from a first beta > 0 to a last one >= it, "
                             f"got {self.viscous_schedule!r}")


@dataclasses.dataclass
class StepRecord:
    """One attempted load step: the load factor aimed at and the Newton history."""
    load_factor: float
    iterations: int
    residual_norms: list
    converged: bool
    reason: str = ""
    stages: list = dataclasses.field(default_factory=list)
    load: str = "main"   # which load factor the step ramped: "main" or "probe"


@dataclasses.dataclass
class Timings:
    assembly: float = 0.0
    linear_solve: float = 0.0
    constitutive_update: float = 0.0
    total: float = 0.0

    def as_dict(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass
class Counters:
    """What the solver actually computed: the evidence that an effect switched off
    removes its work (tests read these, never timings)."""
    return_map_points: int = 0      # quadrature points sent through the Mohr-Coulomb return map
    tangent_points: int = 0         # points of return-map results whose tangent was completed
                                    # (line-search trials that were rejected never are)
    residual_assemblies: int = 0
    jacobian_assemblies: int = 0
    linear_solves: int = 0

    def as_dict(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass
class ProbeLoad:
    """A second, independently ramped load (the probe factor), added to a converged state:
    surface tractions ``[(facet tags, t(x, n) -> ufl vector)]`` and/or a body force
    ``b(x) -> ufl vector`` per unit volume. Both are in the FE frame (y up, tension
    positive) and are multiplied by the probe factor."""
    tractions: list = dataclasses.field(default_factory=list)
    body_force: Callable | None = None

    def __bool__(self):
        return bool(self.tractions) or self.body_force is not None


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
    """Incremental Mohr-Coulomb solve of a 2D body (plane strain, tension positive).

    Two load factors: the main one (``load_factor``, ramped by ``solve(steps, target)``)
    scales gravity (``gravity=True``: body force (0, -unit_weight)) and the ``tractions``
    ``[(facet tags, t(x, n) -> ufl vector)]``; the probe factor (``solve(..., load="probe")``)
    scales the optional :class:`ProbeLoad`, applied on top of a converged main state with
    the main factor held. A support can be released at a converged state
    (:meth:`release_support`): its reaction becomes a fixed nodal load, so the state stays
    in equilibrium and the released boundary can then be loaded by the probe.

    Residual: R(u; v) = int sigma(u) : eps(v) dx - lambda F_main(v) - mu F_probe(v) - f_fixed . v.

    ``elastic_only`` skips the return map (linear elasticity, D = C). Only the terms a
    problem has are compiled and assembled: no body-force integral without gravity, no
    probe form without a probe; ``counters`` records what was computed."""

    def __init__(self, domain, facet_tags, material: MohrCoulomb, dirichlet: list[DirichletSpec],
                 unit_weight: float = 1.0, degree: int = 2, settings: NewtonSettings | None = None,
                 log: Callable[[str], None] | None = None, elastic_only: bool = False,
                 tractions: list | None = None, gravity: bool = True, probe: ProbeLoad | None = None,
                 construction: bool = False, filler_stiffness: float = None):
        self.domain = domain
        self.comm = domain.comm
        self.material = material
        self.settings = settings or NewtonSettings()
        self.degree = degree
        self.elastic_only = elastic_only
        self.log = log or (lambda line: None)
        self.timings = Timings()
        self.counters = Counters()
        self.steps: list[StepRecord] = []
        self.line_search_steps: list[float] = []
        self.viscous_ratio = None  # Duvaut-Lions beta during continuation (None: inviscid)
        self.gravity = bool(gravity) and unit_weight != 0.0
        self.probe = probe if probe else None
        # layer-by-layer construction (start_layer / finish_layer): gravity acts on the placed
        # material (weight 1), the layer being placed is the probe load, the rest is soft
        self.construction = bool(construction)
        self.filler_stiffness = SOFT_FILLER if filler_stiffness is None else float(filler_stiffness)
        if self.construction and (self.probe is not None or not self.gravity):
            raise ValueError("construction uses the probe factor for the layer being placed: no probe, and gravity on")
        if not self.gravity and not tractions and self.probe is None:
            raise ValueError("no load: gravity is off and there are no tractions and no probe")
        self._apex_jacobian = 0.0  # apex-point Jacobian stiffness during a continuation
        # c = 0 under gravity alone: the solution is homogeneous of degree 1 in the load
        self.homogeneous = material.cohesion == 0.0 and not tractions and self.gravity
        self.reached_load_factor = 0.0
        self.reached_probe_factor = 0.0
        self.first_yield_load_factor = None
        self._active = "main"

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
        # material present at each point (all of it, unless the body is built in layers)
        self.placed = np.full(shape[:2], not self.construction)
        self._result = None
        self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
        self._scatter(self.stress_n, self.tangent_n)

        dx = fc.measure_dx(domain, self.quadrature_degree)
        v = ufl.TestFunction(self.V)
        du = ufl.TrialFunction(self.V)
        self.load_factor = fc.Constant(domain, PETSc.ScalarType(0.0))
        self.probe_factor = fc.Constant(domain, PETSc.ScalarType(0.0))
        self.unit_weight = float(unit_weight) if self.gravity else 0.0
        tangent = ufl.as_matrix([[self.tangent_function[4 * i + j] for j in range(4)] for i in range(4)])
        internal = ufl.dot(self.stress_function, _virtual_strain4(v)) * dx
        x, normal = ufl.SpatialCoordinate(domain), ufl.FacetNormal(domain)

        def surface_terms(loads):
            ds = fc.measure_ds(domain, facet_tags, quadrature_degree=2 * degree + 2)
            return [ufl.dot(t(x, normal), v) * ds(int(tag)) for tags, t in loads for tag in tags]

        gravity_vector = ufl.as_vector([0.0, -self.unit_weight])
        if self.construction:
            W_weight = fc.quadrature_space(domain, self.quadrature_degree, 1)
            self.cell_dofs_weight = fc.quadrature_cell_dofs(W_weight)
            self.placed_weight = fc.new_function(W_weight, "placed")     # 1 where material is placed
            self.layer_weight = fc.new_function(W_weight, "layer")       # 1 in the layer being placed
            main_terms = [self.placed_weight[0] * ufl.dot(gravity_vector, v) * dx]
            self.probe = ProbeLoad(body_force=lambda x: self.layer_weight[0] * gravity_vector)
        else:
            main_terms = [ufl.dot(gravity_vector, v) * dx] if self.gravity else []
        main_terms += surface_terms(tractions or [])
        probe_terms = []
        if self.probe is not None:
            if self.probe.body_force is not None:
                probe_terms.append(ufl.dot(self.probe.body_force(x), v) * dx)
            probe_terms += surface_terms(self.probe.tractions)
        #: the integrals of the residual, by name: what this problem assembles
        self.residual_terms = ["internal"] + (["gravity"] if self.gravity and not self.construction else []) \
            + (["gravity:placed", "gravity:layer"] if self.construction else []) \
            + [f"traction:{tag}" for tags, _ in (tractions or []) for tag in tags] \
            + (["probe:body"] if self.probe is not None and self.probe.body_force is not None
               and not self.construction else []) \
            + ([f"probe:traction:{tag}" for tags, _ in self.probe.tractions for tag in tags]
               if self.probe is not None else [])
        residual = internal
        external = sum(main_terms[1:], main_terms[0]) if main_terms else None
        external_probe = sum(probe_terms[1:], probe_terms[0]) if probe_terms else None
        if external is not None:
            residual = residual - self.load_factor * external
        if external_probe is not None:
            residual = residual - self.probe_factor * external_probe
        self.form_residual = fc.compile_form(residual)
        self.form_internal = fc.compile_form(internal)
        self.form_external_unit = fc.compile_form(external) if external is not None else None
        self.form_external_probe = fc.compile_form(external_probe) if external_probe is not None else None
        self.form_jacobian = fc.compile_form(ufl.dot(_virtual_strain4(v), ufl.dot(tangent, _strain4(du))) * dx)
        self.form_area = fc.compile_form(1.0 * dx)

        self.bcs = self._make_bcs(dirichlet, facet_tags)
        self.A = fc.create_matrix(self.form_jacobian)
        self.b = fc.create_vector(self.form_residual)
        self.du = self.A.createVecRight()
        self.ksp = self._make_ksp()
        self.fixed_nodal_load = None   # reactions of released supports (PETSc Vec) or None
        self._assemble_unit_loads()

    def _assemble_unit_loads(self):
        """F_main and F_probe per unit factor, Dirichlet rows zeroed (current supports)."""
        self.external_unit = fc.create_vector(self.form_residual)
        self.external_probe_unit = fc.create_vector(self.form_residual)
        for vec, form in ((self.external_unit, self.form_external_unit),
                          (self.external_probe_unit, self.form_external_probe)):
            if form is not None:
                fc.assemble_residual_into(vec, form, self.form_jacobian, self.bcs)
        self.external_unit_norm = self.external_unit.norm()

    def _factor(self, load: str):
        return self.load_factor if load == "main" else self.probe_factor

    def external_norm(self) -> float:
        """||F_ext|| at the current factors: lambda F_main + mu F_probe + f_fixed."""
        lam, mu = float(self.load_factor.value), float(self.probe_factor.value)
        if mu == 0.0 and self.fixed_nodal_load is None:
            return abs(lam) * self.external_unit_norm
        total = self.external_unit.copy()
        total.scale(lam)
        total.axpy(mu, self.external_probe_unit)
        if self.fixed_nodal_load is not None:
            total.axpy(1.0, self.fixed_nodal_load)
        return total.norm()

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
                if self.construction:
                    # cells of a freshly placed layer next to the filler can have every point at
                    # the cone apex (zero tangent): let MUMPS detect null pivots (ICNTL(24))
                    # instead of failing; the residual test still decides what is accepted
                    pc.setFactorSetUpSolverType()
                    factor = pc.getFactorMatrix()
                    factor.setMumpsIcntl(24, 1)
                    factor.setMumpsCntl(3, 1e-10)
        elif kind == "gmres-gamg":
            # the non-associated tangent is non-symmetric: GMRES, never CG
            ksp.setType("gmres")
            ksp.setTolerances(rtol=1e-12, atol=1e-30, max_it=2000)
            pc.setType("gamg")
        else:
            raise ValueError(f"unknown linear solver {kind!r}")
        return ksp

    # --------------------------------------------------------- constitutive side
    def _scatter(self, stress=None, tangent=None):
        """Stress (cells, points, 4) and/or tangent (cells, points, 4, 4) into the quadrature
        functions the forms read."""
        if stress is not None:
            fc.set_quadrature_values(self.stress_function, self.cell_dofs_stress, stress)
        if tangent is not None:
            fc.set_quadrature_values(self.tangent_function, self.cell_dofs_tangent,
                                     tangent.reshape(tangent.shape[:2] + (16,)))

    def _current_strain(self):
        values = fc.eval_expression(self.strain_expression, self.cells)
        return values.reshape(len(self.cells), self.n_points, 4)

    def constitutive_update(self, tangent: bool = True):
        """Trial stress from the current displacement, return map, scatter to quadrature.

        ``tangent=False`` (line-search trials): the stress only; the tangent is completed
        by ``_complete_tangent`` when a Jacobian is assembled or the state committed, so a
        rejected trial never pays for it."""
        t0 = time.perf_counter()
        strain = self._current_strain()
        trial = self.stress_n + (strain - self.strain_n) @ self.stiffness.T
        shape = trial.shape
        if self.construction and not self.placed.all():
            # (no Duvaut-Lions blend here: run.py switches continuation off for construction)
            stress, tangent, self._result = self._update_partly_placed(trial, strain)
        elif self.elastic_only:
            stress, tangent = trial, np.broadcast_to(self.stiffness, shape + (4,))
            self._result = None
        else:
            self.counters.return_map_points += trial.shape[0] * trial.shape[1]
            result = self.material.return_map(trial.reshape(-1, 4), tangent=tangent)
            stress = result.stress.reshape(shape)
            self._result = result
            # (apex Jacobian stiffness and Duvaut-Lions ratio as they are now, for the tangent)
            self._tangent_recipe = (shape, self._apex_jacobian, self.viscous_ratio)
            if self.viscous_ratio is not None:
                # Duvaut-Lions: sigma = (sigma_trial + beta sigma_inviscid) / (1 + beta)
                beta = self.viscous_ratio
                stress = (trial + beta * stress) / (1.0 + beta)
            self._strain, self._stress, self._tangent = strain, stress, None
            self._scatter(stress=stress)
            self.timings.constitutive_update += time.perf_counter() - t0
            if tangent:
                self._complete_tangent()
            return
        self._strain, self._stress, self._tangent = strain, stress, tangent
        self._scatter(stress, tangent)
        self.timings.constitutive_update += time.perf_counter() - t0

    def _complete_tangent(self):
        """The tangent of the current state, if the last update left it out: the return
        map's consistent tangent, with ``apex_jacobian_stiffness * C`` at apex points
        during the continuations (search direction only: the stress, hence the residual,
        is untouched) and the Duvaut-Lions blend (C + beta D) / (1 + beta)."""
        if self._tangent is not None:
            return
        t0 = time.perf_counter()
        shape, apex_stiffness, beta = self._tangent_recipe
        tangent = self._result.compute_tangent().reshape(shape + (4,))
        self.counters.tangent_points += shape[0] * shape[1]
        if apex_stiffness:
            apex = (self._result.return_type == APEX).reshape(shape[:2])
            if apex.any():
                tangent = np.array(tangent)
                tangent[apex] = apex_stiffness * self.stiffness
        if beta is not None:
            tangent = (self.stiffness + beta * tangent) / (1.0 + beta)
        self._tangent = tangent
        self._scatter(tangent=tangent)
        self.timings.constitutive_update += time.perf_counter() - t0

    def _update_partly_placed(self, trial, strain):
        """Return map at the placed points only; the material not yet placed is a soft
        elastic filler, sigma = sigma_n + s C (eps - eps_n), s = ``filler_stiffness`` (default
        SOFT_FILLER = 1e-4): it carries almost no load and hardly constrains the placed
        layers; smaller s is closer to empty space. On a mesh that conforms to the layers
        (``PileMeshSpec.layers``) each layer's free surface is straight at the slope; on a
        plain mesh the layers are staircases of whole cells whose steeper facets lean on the
        filler. The book's chapter "What selects the root" measures the effect of s."""
        placed = self.placed.reshape(-1)
        flat = trial.reshape(-1, 4)
        stress = np.empty_like(flat)
        tangent = np.empty((flat.shape[0], 4, 4))
        soft = ~placed
        stress[soft] = (self.stress_n.reshape(-1, 4)[soft]
                        + self.filler_stiffness * ((strain - self.strain_n).reshape(-1, 4)[soft] @ self.stiffness.T))
        tangent[soft] = self.filler_stiffness * self.stiffness
        if self.elastic_only:
            stress[placed], tangent[placed] = flat[placed], self.stiffness
            return stress.reshape(trial.shape), tangent.reshape(trial.shape + (4,)), None
        self.counters.return_map_points += int(placed.sum())
        self.counters.tangent_points += int(placed.sum())
        result = self.material.return_map(flat[placed])
        stress[placed], tangent[placed] = result.stress, result.tangent
        return_type = np.full(flat.shape[0], ELASTIC, dtype=result.return_type.dtype)
        return_type[placed] = result.return_type
        increment = np.zeros_like(flat)
        increment[placed] = result.plastic_strain_increment
        full = ReturnResult(stress=stress, tangent=tangent, return_type=return_type,
                            plastic_strain_increment=increment)
        return stress.reshape(trial.shape), tangent.reshape(trial.shape + (4,)), full

    # ------------------------------------------------------------- construction
    def start_layer(self, layer_mask: np.ndarray) -> int:
        """Place the material at the quadrature points ``layer_mask`` (cells, points) from
        the current converged state: unstressed, strain measured from now on; its weight
        is then ramped by ``solve(steps, load="probe")``. Returns the points placed."""
        new = np.asarray(layer_mask, dtype=bool) & ~self.placed
        self.strain_n[new] = self._current_strain()[new]
        self.stress_n[new] = 0.0
        self.tangent_n[new] = self.stiffness
        self.placed |= new
        fc.set_quadrature_values(self.layer_weight, self.cell_dofs_weight, new[..., None].astype(float))
        self.probe_factor.value = 0.0
        self.reached_probe_factor = 0.0
        self._assemble_unit_loads()
        self._restore(self._reached_active())
        return int(self.comm.allreduce(int(new[: fc.num_owned_cells(self.domain)].sum()), op=MPI.SUM))

    def finish_layer(self) -> None:
        """The layer's weight (probe factor 1) becomes part of the placed weight."""
        if self.reached_probe_factor != 1.0:
            raise RuntimeError("finish_layer before the layer's weight was fully applied")
        fc.set_quadrature_values(self.placed_weight, self.cell_dofs_weight, self.placed[..., None].astype(float))
        fc.set_quadrature_values(self.layer_weight, self.cell_dofs_weight, np.zeros(self.placed.shape + (1,)))
        self.probe_factor.value = 0.0
        self.reached_probe_factor = 0.0
        self._assemble_unit_loads()

    def quadrature_points(self) -> np.ndarray:
        """Coordinates (cells, points, 2) of every local quadrature point."""
        x_expr = fc.expression(ufl.SpatialCoordinate(self.domain), self.points)
        return fc.eval_expression(x_expr, self.cells).reshape(len(self.cells), self.n_points, 2)

    # -------------------------------------------------------------------- Newton
    def _assemble_residual(self):
        t0 = time.perf_counter()
        fc.assemble_residual_into(self.b, self.form_residual, self.form_jacobian, self.bcs)
        if self.fixed_nodal_load is not None:
            self.b.axpy(-1.0, self.fixed_nodal_load)
        self.counters.residual_assemblies += 1
        self.timings.assembly += time.perf_counter() - t0
        return self.b.norm()

    def _assemble_jacobian(self):
        self._complete_tangent()   # (a no-op when _newton has completed it)
        t0 = time.perf_counter()
        fc.assemble_matrix_into(self.A, self.form_jacobian, self.bcs)
        self.counters.jacobian_assemblies += 1
        self.timings.assembly += time.perf_counter() - t0

    def _solve_linear(self):
        t0 = time.perf_counter()
        self.b.scale(-1.0)
        self.counters.linear_solves += 1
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
        self._factor(self._active).value = load_factor
        reference = self.external_norm()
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
            self._complete_tangent()   # (constitutive work, outside the assembly's timing)
            self._assemble_jacobian()
            if not self._solve_linear():
                return False, iteration, norms, "linear solve failed (singular or ill-conditioned tangent)"
            norm = self._line_search(norm)
            norms.append(norm)
        return False, s.max_iterations, norms, f"no convergence in {s.max_iterations} iterations"

    def _line_search(self, norm_before):
        """Apply u += alpha du and return the new residual norm (residual assembled and
        stress scattered for the accepted step; its tangent follows when needed).

        Backtracking on ||R||: alpha = 1, 1/2, ... (at most ``line_search_max`` halvings)
        until ||R|| <= (1 - 1e-4 alpha) ||R_before||. Full Newton steps on the non-smooth
        Mohr-Coulomb surface can cycle between elastic and plastic states; a step that
        does not reduce the residual is shortened. Near the solution alpha = 1 is always
        accepted, so quadratic convergence is kept. Trials evaluate stresses only; the
        tangent is computed for the accepted one, when the next Jacobian needs it."""
        alpha, taken = 1.0, 0.0
        for _ in range(self.settings.line_search_max + 1):
            self.u.vector.axpy(alpha - taken, self.du)
            fc.update_ghosts(self.u)
            taken = alpha
            self.constitutive_update(tangent=False)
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
        return R. beta is raised geometrically from ``viscous_schedule[0]``, by a factor
        ``viscous_growth`` at first; each stage starts from the last *converged* stage
        (solved to ``continuation_rtol``). A stage that fails is retried from that state
        with the square root of the factor, down to ``viscous_min_growth`` (a converged stage
        raises it to the power 1.5 again, up to ``viscous_growth``): a failed stage
        is never built upon (on 20k cells a diverged beta = 1000 stage left a state whose
        tangent MUMPS could not factorise, and every later stage failed from it). From
        beta = ``inviscid_attempt_from`` on, each converged stage is also tried as the
        start of the inviscid problem (beta = None) at full tolerance, which alone is
        accepted, so the solution does not depend on the regularisation: it is only a path
        to a good starting point for Newton."""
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
            self.log(f"    beta {'inf' if beta is None else f'{beta:g}':>8}: {iterations:2d} iterations, "
                     f"|R| {norms[-1]:.3e} ({reason})")
            return result

        s = self.settings
        schedule = tuple(s.viscous_schedule)
        beta, growth = float(schedule[0]), float(s.viscous_growth)
        beta_max = float(schedule[-1])
        beta_done, u_done = None, None
        tried_from = None   # (beta of the stage the last short inviscid attempt started from, its reason)
        # (no stall test in the regularised stages: one that converges slowly is still the
        # path; on the default below-repose mesh, psi = 0, beta = 1e5 needed 25 iterations)
        while True:
            ok, _, norms, reason = stage(beta, restart=beta_done is None, rtol=s.continuation_rtol,
                                         max_iterations=s.max_iterations)
            if ok:
                if beta_done is not None:
                    growth = min(growth ** 1.5, float(s.viscous_growth))  # (after a cut: recover)
                beta_done, u_done = beta, self.u.x.array.copy()
                if beta >= s.inviscid_attempt_from or beta >= beta_max:
                    ok, _, norms, reason = stage(None, restart=False, rtol=None,
                                                 max_iterations=s.inviscid_attempt_iterations,
                                                 stall=s.stall_iterations)
                    if ok:
                        return ok, total, norms, reason, stages
                    tried_from = (beta_done, reason)
                    self.u.x.array[:] = u_done  # back to the regularised solution, raise beta
                if beta >= beta_max:
                    break
            else:
                if beta_done is None:
                    reason = f"viscous continuation: no convergence at the first beta = {beta:g} ({reason})"
                    return False, total, norms, reason, stages
                self.u.x.array[:] = u_done
                growth = math.sqrt(growth)
                if growth < s.viscous_min_growth:
                    break
            beta = min(beta_max, (beta_done if beta_done is not None else beta) * growth)
        # last resort: the inviscid problem from the last converged stage, all iterations;
        # not when the short attempt from that same state already ended for a reason other
        # than its iteration cap (it would repeat step for step)
        self.u.x.array[:] = u_done
        if tried_from is not None and tried_from[0] == beta_done and not tried_from[1].startswith("no convergence"):
            ok, reason = False, tried_from[1]
        else:
            ok, _, norms, reason = stage(None, restart=False, rtol=None, max_iterations=s.max_iterations,
                                         stall=s.stall_iterations)
        if not ok:
            reason = (f"viscous continuation stopped at beta = {beta_done:g} (largest converged; "
                      f"inviscid problem from there: {reason})")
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
                self.material = target.with_dilatancy(psi_aim)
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
        self._complete_tangent()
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

    def _reached_active(self) -> float:
        return self.reached_load_factor if self._active == "main" else self.reached_probe_factor

    def _restore(self, load_factor):
        """Back to the last converged state (displacement, stress, tangent, load)."""
        self.u.x.array[:] = self.u_saved
        # the active factor back to where it stood; the other one to its reached value
        self.load_factor.value = load_factor if self._active == "main" else self.reached_load_factor
        self.probe_factor.value = load_factor if self._active == "probe" else self.reached_probe_factor
        self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
        self._scatter(self.stress_n, self.tangent_n)

    def _elastic_to_first_yield(self, target: float) -> float:
        """From the unloaded state with c > 0: the load factor of first yield, reached in
        one step, so that no purely elastic load steps are taken.

        Under proportional loading an elastic stress is lambda sigma_1, and the yield
        function f = g(sigma) - 2 c cos(phi), g = (s1 - s3) + (s1 + s3) sin(phi), is
        homogeneous in g: first yield is at lambda_y = min 2 c cos(phi) / g(sigma_1) over
        the points with g(sigma_1) > 0. One linear solve at ``target`` (the first Newton
        iteration from u = 0, whose tangent is C) gives sigma_1; u is scaled to lambda_y,
        the stress is re-evaluated through the return map (still elastic) and the step is
        accepted on the same residual test as any other. Returns the factor reached."""
        t0 = time.perf_counter()
        factor = self._factor("main")
        factor.value = target
        self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
        self._scatter(self.stress_n, self.tangent_n)
        norm0 = self._assemble_residual()
        self._assemble_jacobian()
        if not self._solve_linear():
            self._restore(0.0)
            return 0.0
        self.u.vector.axpy(1.0, self.du)
        fc.update_ghosts(self.u)
        stress_unit = (self._current_strain() @ self.stiffness.T).reshape(-1, 4) / target
        two_c_cos = 2.0 * self.material.cohesion * math.cos(math.radians(self.material.friction_deg))
        g_unit = self.material.yield_function(stress_unit) + two_c_cos
        positive = g_unit > 0
        local = float(np.min(two_c_cos / g_unit[positive])) if np.any(positive) else math.inf
        first_yield = self.comm.allreduce(local, op=MPI.MIN)
        self.first_yield_load_factor = first_yield
        reach = min(first_yield, target)
        self.u.x.array[:] *= reach / target
        factor.value = reach
        self.constitutive_update()
        norm = self._assemble_residual()
        ok = norm <= self.settings.atol + self.settings.rtol * self.external_norm()
        record = StepRecord(reach, 1, [float(norm0), float(norm)], ok,
                            "elastic up to the first yield" if ok else "elastic jump not in equilibrium")
        self.steps.append(record)
        self.timings.total += time.perf_counter() - t0
        if not ok:
            self._restore(0.0)
            return 0.0
        self._commit()
        self.reached_load_factor = reach
        self.log(f"elastic solve: first yield at load factor {first_yield:.6g}; jumped to {reach:.6g} "
                 f"(|R| {norm:.3e})")
        return reach

    def solve(self, steps: int, target: float = 1.0, progress: bool = False, load: str = "main"):
        """Ramp a load factor (``load``: "main" = gravity and tractions, "probe" = the
        probe load with the main factor held) from its current value to ``target`` in
        ``steps`` equal increments, cutting a failing increment in half (up to
        ``max_step_cuts`` times). With c > 0, from the unloaded state, the main factor
        first jumps to first yield (``_elastic_to_first_yield``).

        Returns the reached factor; raises ``SolveFailed`` (state kept at the last
        converged factor) when an increment cannot be completed."""
        if load not in ("main", "probe"):
            raise ValueError(f"load must be 'main' or 'probe', got {load!r}")
        if load == "probe" and self.probe is None:
            raise ValueError("this solver has no probe load")
        self._active = load
        # (in a layered pour the probe factor is the weight factor of the layer being placed)
        label = "load factor" if load == "main" else ("layer load factor" if self.construction else "probe factor")
        homogeneous = (self.homogeneous and load == "main" and self.fixed_nodal_load is None
                       and float(self.probe_factor.value) == 0.0)
        t_start = time.perf_counter()
        self.u_saved = self.u.x.array.copy()
        reached = self.reached_load_factor if load == "main" else self.reached_probe_factor
        if (load == "main" and reached == 0.0 and self.settings.jump_to_first_yield and not self.elastic_only
                and self.material.cohesion > 0 and self.fixed_nodal_load is None
                and float(self.probe_factor.value) == 0.0 and target > 0):
            reached = self._elastic_to_first_yield(target)
            self.u_saved = self.u.x.array.copy()
        nominal = (target - reached) / steps
        increment = nominal
        cuts = 0
        step_number = 0
        while reached < target - 1e-14 * max(1.0, abs(target)):
            aim = min(target, reached + increment)
            if target - aim <= 1e-12 * max(1.0, abs(target)):
                aim = target   # no round-off remainder step (0.9999999999999999)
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
            record = StepRecord(aim, iterations, [float(n) for n in norms], ok, reason, load=load)
            rounds = 0
            # a layer of a pour at (or near) its limit state: Newton converges only linearly
            # (at repose the fresh top layer is a strip that can slide; with the active set
            # fixed the line search takes alpha = 1/2 at every iteration, the signature of a
            # singular Jacobian at the solution), and a smaller step is as hard, so Newton
            # continues from where it stopped while each round at least halves the residual
            layer_step = self.construction and load == "probe"
            round_start = norms[0] if norms else math.inf
            while (not ok and (homogeneous or layer_step) and not direct and rounds < self.settings.max_step_cuts
                   and reason.startswith("no convergence")
                   and norms[-1] < 0.5 * (norms[0] if homogeneous else round_start)):
                # homogeneous problem: a smaller increment is the same problem scaled, so a
                # step cut cannot help; Newton continues from where it stopped while it progresses
                rounds += 1
                round_start = norms[-1]
                why = "homogeneous problem" if homogeneous else "layer step converging linearly"
                self.log(f"  {label} {aim:.6f}: {record.iterations} iterations, |R| {norms[-1]:.3e}; "
                         f"{why}: Newton continues")
                ok, more, more_norms, reason = self._newton(aim, restart=False)
                norms = record.residual_norms + [float(n) for n in more_norms[1:]]
                record = StepRecord(aim, record.iterations + more, norms, ok, reason, load=load)
            # continuations for a failing step: the requested ("always") one first, then the
            # "on-failure" ones, viscous before dilatancy (below repose, psi = 0, 13.5k cells:
            # the viscous path converged in 127 iterations, the dilatancy path stopped at
            # psi = 0.86 after 500)
            order = (["dilatancy"] if dilatancy_first else []) + (["viscous"] if direct else [])
            if self.settings.viscous_continuation == "on-failure":
                order.append("viscous")
            if non_associated and self.settings.dilatancy_continuation == "on-failure":
                order.append("dilatancy")
            # the one-line reason of a failed step names every attempt, in order
            attempts = [] if (direct or dilatancy_first) else [f"Newton: {reason}"]
            for path in order:
                if ok:
                    break
                first = record.stages or [{"first_attempt": record.residual_norms}]
                self._restore(reached)
                if path == "dilatancy":
                    psi_start = (self.material.friction_deg if self.settings.dilatancy_start is None
                                 else self.settings.dilatancy_start)
                    self.log(f"  {label} {aim:.6f}: failed ({reason}); dilatancy continuation from psi = {psi_start:g}")
                    ok, more, norms, reason, stages = self._dilatancy_continuation(aim)
                else:
                    if not direct:
                        self.log(f"  {label} {aim:.6f}: failed ({reason}); viscoplastic continuation")
                    ok, more, norms, reason, stages = self._continuation(aim)
                attempts.append(reason)
                if not ok:
                    reason = "; then ".join(attempts)
                record = StepRecord(aim, record.iterations + more, [float(n) for n in norms], ok, reason,
                                    stages=first + stages, load=load)
            self.steps.append(record)
            iterations, norms = record.iterations, record.residual_norms
            if ok:
                step_number += 1
                self._commit()
                reached = aim
                if load == "main":
                    self.reached_load_factor = reached
                else:
                    self.reached_probe_factor = reached
                line = (f"step {step_number:3d}  {label} {aim:.6f}  iterations {iterations:2d}  "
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
                self.log(f"step cut: {label} {aim:.6f} failed after {iterations} iterations ({reason}); "
                         f"|R| {norms[-1]:.3e}")
                # c = 0 under gravity alone, first step from the unloaded state: a smaller
                # increment is the same problem scaled (homogeneous of degree 1), so a step
                # cut replays the same failure; stop now with the reason
                replay = homogeneous and reached == 0.0
                if cuts > self.settings.max_step_cuts or replay:
                    self.timings.total += time.perf_counter() - t_start
                    if progress and self.comm.rank == 0:
                        print(file=sys.stderr)
                    why = ("; c = 0 and gravity only: a smaller first step is the same problem scaled, "
                           "so step cuts cannot help" if replay else "")
                    raise SolveFailed(
                        f"Newton failed at {label} {aim:.6g} ({reason}) after {cuts - 1} step cuts; "
                        f"last converged {label} {reached:.6g}{why}", reached, float(norms[-1]))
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
        self._restore(self._reached_active())

    def residual_norm(self, load_factor: float) -> tuple[float, float]:
        """(||R||, ||F_ext||) for the current stress state at ``load_factor`` (Dirichlet
        rows zeroed): a discrete equilibrium check of a prescribed stress field."""
        self.load_factor.value = load_factor
        return self._assemble_residual(), self.external_norm()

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
        b = self._unconstrained_residual()
        n_owned = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        local = b.array_r
        dofs = np.asarray(base_dofs_y)
        dofs = dofs[dofs < n_owned]
        return self.comm.allreduce(float(local[dofs].sum()), op=MPI.SUM)

    def _unconstrained_residual(self):
        """F_int - lambda F_main - mu F_probe - f_fixed, assembled without supports."""
        b = fc.assemble_plain_vector(self.form_internal)
        for form, factor in ((self.form_external_unit, self.load_factor),
                             (self.form_external_probe, self.probe_factor)):
            if form is not None and float(factor.value) != 0.0:
                b.axpy(-float(factor.value), fc.assemble_plain_vector(form))
        if self.fixed_nodal_load is not None:
            b.axpy(-1.0, self.fixed_nodal_load)
        return b

    def external_force_y(self) -> float:
        """Sum of the vertical external nodal forces (gravity, probe, released reactions) at
        the current factors, every dof (owned, summed over ranks); y up."""
        total = None
        for form, factor in ((self.form_external_unit, self.load_factor),
                             (self.form_external_probe, self.probe_factor)):
            if form is not None and float(factor.value) != 0.0:
                vec = fc.assemble_plain_vector(form)
                vec.scale(float(factor.value))
                total = vec if total is None else (total.axpy(1.0, vec) or total)
        n_owned = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        local = 0.0
        if total is not None:
            local += float(total.array_r[1:n_owned:2].sum())
        if self.fixed_nodal_load is not None:
            local += float(self.fixed_nodal_load.array_r[1:n_owned:2].sum())
        return self.comm.allreduce(local, op=MPI.SUM)

    def release_support(self, name: str, component: int | None = None) -> np.ndarray:
        """Replace the support ``name`` (its ``component``, or all) by its reaction at the
        current converged state, held as a fixed nodal load f_fixed: equilibrium and the
        state are unchanged, and the released dofs are free from now on (a probe traction
        on them is then force controlled). Returns the released reaction force [Fx, Fy]
        (the force the support exerted on the body, FE frame)."""
        chosen = [i for i, (comp, spec, _) in enumerate(self.dirichlet_dofs)
                  if spec.name == name and (component is None or comp == component)]
        released = [self.dirichlet_dofs[i] for i in chosen]
        if not released:
            raise ValueError(f"no support named {name!r}" + ("" if component is None else f" in component {component}"))
        reaction = self._unconstrained_residual()
        n_owned = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        self.dirichlet_dofs = [e for i, e in enumerate(self.dirichlet_dofs) if i not in chosen]
        self.bcs = [bc for i, bc in enumerate(self.bcs) if i not in chosen]
        still_supported = np.zeros(reaction.getLocalSize(), dtype=bool)
        for _, _, dofs in self.dirichlet_dofs:   # e.g. a segment's end vertex shared with the base
            still_supported[np.asarray(dofs)[np.asarray(dofs) < n_owned]] = True
        mask = np.zeros(reaction.getLocalSize(), dtype=bool)
        force = np.zeros(2)
        for comp, _, dofs in released:
            owned = np.asarray(dofs)[np.asarray(dofs) < n_owned]
            owned = owned[~still_supported[owned]]
            mask[owned] = True
            force[comp] += reaction.array_r[owned].sum()
        # at a support R = F_int - F_ext is the force the support exerts on the body; held as
        # a load it enters the residual with -1: R(u) - f_fixed = 0, so f_fixed = R(u_n)
        force = self.comm.allreduce(force, op=MPI.SUM)
        values = np.where(mask, reaction.array_r, 0.0)
        if self.fixed_nodal_load is None:
            self.fixed_nodal_load = self.b.duplicate()
            self.fixed_nodal_load.set(0.0)
        with self.fixed_nodal_load.localForm() as local:
            local.array[: len(values)] += values
        self._assemble_unit_loads()
        self.log(f"support {name!r} released: reaction ({force[0]:.6g}, {force[1]:.6g}) held as a nodal load")
        return force

    # ------------------------------------------------------------- stored states
    STATE_FIELDS = ("stress_n", "strain_n", "plastic_strain", "plastic_strain_eq", "plastic_n", "tangent_n")

    def state(self) -> dict | None:
        """The converged state, independent of the partition: the owned cells' quadrature
        arrays with their midpoints and the owned displacement nodes with their
        coordinates, gathered on rank 0 (None on the other ranks). :meth:`load_state`
        matches cells and nodes by position, so the state can be loaded on any number of
        ranks, and a state from another mesh is refused."""
        n_cells = fc.num_owned_cells(self.domain)
        n_nodes = self.V.dofmap.index_map.size_local
        local = {name: np.asarray(getattr(self, name))[:n_cells] for name in self.STATE_FIELDS}
        local["cell_midpoints"] = fc.cell_midpoints(self.domain)[:n_cells]
        local["node_coordinates"] = fc.node_coordinates(self.V)[:n_nodes]
        local["u"] = self.u_saved.reshape(-1, 2)[:n_nodes]
        pieces = self.comm.gather(local, root=0)
        if self.comm.rank != 0:
            return None
        data = {k: np.concatenate([piece[k] for piece in pieces]) for k in local}
        data["load_factor"] = np.array(self.reached_load_factor)
        data["probe_factor"] = np.array(self.reached_probe_factor)
        data["first_yield_load_factor"] = np.array(np.nan if self.first_yield_load_factor is None
                                                   else self.first_yield_load_factor)
        return data

    @staticmethod
    def _match(stored: np.ndarray, local: np.ndarray, what: str, scale: float) -> np.ndarray:
        """Row of ``stored`` at each point of ``local`` (same positions to 1e-9 of the size)."""
        keys = {tuple(k): i for i, k in enumerate(np.round(stored / scale, 9))}
        rows = np.array([keys.get(tuple(k), -1) for k in np.round(local / scale, 9)], dtype=np.int64)
        if len(stored) == 0 or np.any(rows < 0):
            raise ValueError(f"the stored state belongs to another mesh (a {what} of this mesh is not in it)")
        return rows

    def load_state(self, data: dict) -> None:
        """Start from a stored converged state (:meth:`state`; ``data`` on every rank).
        Raises ValueError when the mesh does not match."""
        mid = fc.cell_midpoints(self.domain)
        scale = max(1.0, float(np.abs(mid).max()))
        cells = self._match(np.asarray(data["cell_midpoints"]), mid, "cell", scale)
        nodes = self._match(np.asarray(data["node_coordinates"]), fc.node_coordinates(self.V), "node", scale)
        for name in self.STATE_FIELDS:
            current = getattr(self, name)
            value = np.asarray(data[name])[cells]
            if value.shape != current.shape:
                raise ValueError(f"stored state field {name}: shape {value.shape}, expected {current.shape}")
            setattr(self, name, value.astype(current.dtype).copy())
        self.u.x.array[:] = np.asarray(data["u"])[nodes].reshape(-1)
        self.u_saved = self.u.x.array.copy()
        self.reached_load_factor = float(data["load_factor"])
        self.reached_probe_factor = float(data["probe_factor"])
        first_yield = float(data.get("first_yield_load_factor", np.nan))
        self.first_yield_load_factor = None if math.isnan(first_yield) else first_yield
        self.load_factor.value = self.reached_load_factor
        self.probe_factor.value = self.reached_probe_factor
        self._strain, self._stress, self._tangent = self.strain_n, self.stress_n, self.tangent_n
        self._scatter(self.stress_n, self.tangent_n)

    def weight(self) -> float:
        """Total weight rho g |Omega| at the current load factor."""
        return float(self.load_factor.value) * self.unit_weight * fc.assemble_scalar(self.form_area, self.comm)

    def mesh_sizes(self):
        n_cells = self.comm.allreduce(fc.num_owned_cells(self.domain), op=MPI.SUM)
        n_dofs = self.V.dofmap.index_map.size_global * self.V.dofmap.index_map_bs
        return {"cells": int(n_cells), "dofs": int(n_dofs), "quadrature_points": int(n_cells * self.n_points),
                "displacement_degree": self.degree, "quadrature_degree": self.quadrature_degree}
