"""Newton's method at a fixed load factor, with a backtracking line search.

Convergence is declared on the residual actually reached,

    ||R(u)|| <= atol + rtol ||F_ext||     (F_ext at the current load factors),

never on a solver flag. An attempt stops without convergence on a non-finite residual,
on a failed linear solve, when the residual has grown 1000-fold over its smallest value
(after 6 iterations), when it has not halved over ``stall`` iterations (``stall`` > 0),
or after ``max_iterations``.

The loop works on a :class:`NonlinearSystem` (the solver facade provides one): it knows
nothing of dolfinx, of the material, or of how the constitutive update is done; the
update mode is passed through to ``system.update``. The line search and the linear solve
are the two replaceable pieces: :func:`backtracking_line_search` and ``system.solve_linear``.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import model.fem.petsc_options as petsc_options
from model.fem.line_search import energy_line_search, merit_line_search, residual_line_search
from model.fem.timing import timed


#: the Newton drivers: the project's own loop, or PETSc SNES with the project's callbacks
NONLINEAR_SOLVERS = ("newton", "snes")
#: when the plain Newton attempts put apex_jacobian_stiffness C in the Jacobian at apex points
APEX_TANGENTS = ("never", "on-failure", "always")
#: the option prefixes a scene may pass (``solver.petsc_options``), without the leading "-"
OPTION_PREFIXES = petsc_options.OPTION_PREFIXES
PetscOptionError = petsc_options.PetscOptionError


def check_petsc_options(options, linear_solver: str | None = None) -> dict:
    """``{name without "-": value as the SNES sets it}`` (``petsc_options.option_texts``:
    ``true`` an empty value, ``false`` PETSc's false); with ``linear_solver`` also checked by
    PETSc on the SNES of that linear solver (``petsc_options.checked_options``: every option
    used, every value accepted). Raises :class:`PetscOptionError` (a ValueError) naming the
    first bad entry."""
    if linear_solver is None:
        return petsc_options.option_texts(options)
    return petsc_options.checked_options(options, linear_solver)


@dataclasses.dataclass
class NewtonSettings:
    """Newton, step control and continuation settings (the scene's ``[solver]`` table and
    the fixed parameters of the continuations)."""
    rtol: float = 1e-10          # relative to ||F_ext|| at the current load factor
    atol: float = 1e-13
    max_iterations: int = 40
    max_step_cuts: int = 6
    linear_solver: str = "mumps"  # linear.LINEAR_SOLVERS: mumps | mumps-ldlt | mumps-reuse | petsc-lu | gmres-gamg
    line_search_max: int = 8      # backtracking halvings (bisections) per Newton iteration (0: plain Newton)
    # line_search.SEARCHES: "residual" (backtracking on ||R||) or "merit" (bisection on the sign of
    # R(u + alpha d) . d; associated flow only, psi < phi keeps "residual")
    line_search: str = "residual"
    # c = 0 under gravity alone: a load step after the first starts from the converged state
    # scaled to its load factor (sequencing.scaled_start; exact, so Newton needs no iteration)
    homogeneous_scaling: bool = False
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
    # returned to the apex during the dilatancy continuation (their exact tangent is 0, which
    # makes the tangent of a cell with all its points there singular)
    apex_jacobian_stiffness: float = 1e-3
    # the same apex stiffness in the Jacobian of the plain Newton attempts: "never" (the exact
    # tangent), "on-failure" (from the iteration whose linear solve failed on, that solve
    # repeated with it) or "always". With c = 0 a point returned to the apex has a zero
    # tangent; where cells have their points there the tangent is singular
    apex_tangent: str = "never"
    # linear_solver = "mumps-reuse" (factor_reuse.ReuseSettings): renew the factors when a solve
    # took reuse_refactor_after FGMRES iterations or more, allow reuse_max_krylov with old
    # factors; blr_tolerance > 0: block low-rank MUMPS factors (ICNTL(35), CNTL(7)), which
    # FGMRES corrects (the other linear solvers ignore it: their factors are used alone)
    reuse_refactor_after: int = 5
    reuse_max_krylov: int = 10
    blr_tolerance: float = 0.0
    # Levenberg-Marquardt: the Jacobian is J + mu K_e with mu = jacobian_shift ||R|| / ||F_ext||
    # (0: Newton); the residual is exact, so the answer is unchanged
    jacobian_shift: float = 0.0
    # "newton": the project's loop (newton()); "snes": PETSc SNES with the same residual,
    # Jacobian, line search and convergence test (model/fem/snes.py), plus petsc_options
    nonlinear_solver: str = "newton"
    # {"snes_linesearch_type": "bt", "ksp_type": ..., ...} for nonlinear_solver = "snes"
    petsc_options: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        if self.nonlinear_solver not in NONLINEAR_SOLVERS:
            raise ValueError(f"nonlinear_solver must be one of {', '.join(NONLINEAR_SOLVERS)}, "
                             f"got {self.nonlinear_solver!r}")
        # (with snes, PETSc itself checks them, before any meshing: petsc_options.checked_options)
        self.petsc_options = check_petsc_options(
            self.petsc_options, self.linear_solver if self.nonlinear_solver == "snes" else None)
        # (a factor <= 1 would repeat the same beta for ever)
        if not (self.viscous_growth > 1.0 and self.viscous_min_growth > 1.0):
            raise ValueError(f"viscous_growth ({self.viscous_growth}) and viscous_min_growth "
                             f"({self.viscous_min_growth}) must be > 1")
        if not (1 <= self.reuse_refactor_after <= self.reuse_max_krylov and 0.0 <= self.blr_tolerance < 1.0):
            raise ValueError(f"reuse settings: need 1 <= reuse_refactor_after ({self.reuse_refactor_after}) <= "
                             f"reuse_max_krylov ({self.reuse_max_krylov}) and blr_tolerance in [0, 1) "
                             f"({self.blr_tolerance})")
        if not 0.0 <= self.jacobian_shift <= 1e3:
            raise ValueError(f"jacobian_shift ({self.jacobian_shift}) must be in [0, 1000]")
        if self.jacobian_shift and self.nonlinear_solver == "snes":
            raise ValueError("jacobian_shift (Levenberg-Marquardt) is applied by the project's Newton loop only: "
                             "use nonlinear_solver = newton, or jacobian_shift = 0 with snes")
        if self.apex_tangent not in APEX_TANGENTS:
            raise ValueError(f"apex_tangent must be one of {', '.join(APEX_TANGENTS)}, got {self.apex_tangent!r}")
        if not 0.0 < self.apex_jacobian_stiffness <= 1.0:
            raise ValueError(f"apex_jacobian_stiffness ({self.apex_jacobian_stiffness}) must be in (0, 1]")
        if not (len(self.viscous_schedule) >= 1 and 0 < self.viscous_schedule[0] <= self.viscous_schedule[-1]):
            raise ValueError(f"viscous_schedule must run from a first beta > 0 to a last one >= it, "
                             f"got {self.viscous_schedule!r}")


@dataclasses.dataclass
class NewtonResult:
    """One Newton attempt: converged or not, iterations made, ||R|| after each (index 0:
    the start), and why it stopped. Continuations add the ``stages`` they went through."""
    converged: bool
    iterations: int
    residual_norms: list
    reason: str
    stages: list = dataclasses.field(default_factory=list)


class NonlinearSystem(Protocol):
    """What Newton needs of the discretised problem (the solver facade implements it)."""
    u: object

    def set_factor(self, load: str, value: float) -> None: ...
    def external_norm(self) -> float: ...
    def start_from_converged(self) -> None: ...
    def update(self, mode, tangent: bool = True) -> None: ...
    def assemble_residual(self) -> float: ...
    def assemble_jacobian(self) -> None: ...
    def solve_linear(self, exact: bool = False) -> bool: ...
    def step(self, alpha: float) -> None: ...
    def newton(self, load_factor: float, load: str = "main", **attempt) -> "NewtonResult": ...
    # (the merit line search also reads the residual vector b and the direction du)


def backtracking_line_search(system: NonlinearSystem, mode, norm_before: float, max_halvings: int) -> tuple[float, float]:
    """Apply u += alpha du and return (new ||R||, alpha); the residual is assembled and the
    stress scattered for the accepted step (its tangent follows when needed).

    Backtracking on ||R|| (``line_search.residual_backtracking``): alpha = 1, 1/2, ... (at
    most ``max_halvings`` halvings) until ||R|| <= (1 - 1e-4 alpha) ||R_before||. Full Newton
    steps on the non-smooth Mohr-Coulomb surface can cycle between elastic and plastic
    states; a step that does not reduce the residual is shortened. Near the solution
    alpha = 1 is accepted, so quadratic convergence is kept. Trials evaluate stresses only."""
    with timed("line_search"):
        return residual_line_search(system, mode, norm_before, max_halvings)


def merit_line_search_timed(system: NonlinearSystem, mode, norm_before: float, max_halvings: int) -> tuple[float, float]:
    """``line_search.merit_line_search`` (bisection on R(u + alpha d) . d), timed as "line_search"."""
    with timed("line_search"):
        return merit_line_search(system, mode, norm_before, max_halvings)


def energy_line_search_timed(system: NonlinearSystem, mode, norm_before: float, max_halvings: int) -> tuple[float, float]:
    """``line_search.energy_line_search`` (Armijo on the potential), timed as "line_search"."""
    with timed("line_search"):
        return energy_line_search(system, mode, norm_before, max_halvings)


#: the line searches by scene name (``solver.line_search``)
LINE_SEARCHES = {"residual": backtracking_line_search, "merit": merit_line_search_timed,
                 "energy": energy_line_search_timed}


def newton(system: NonlinearSystem, load: str, load_factor: float, mode, settings: NewtonSettings, *,
           restart: bool = True, rtol: float | None = None, max_iterations: int | None = None,
           stall: int = 0, line_search=backtracking_line_search, alphas: list | None = None) -> NewtonResult:
    """Newton iterations at the fixed factor ``load_factor`` of ``load``, from the last
    converged state (``restart``: iteration 0 reuses its stress and tangent) or from the
    current displacement (continuation stages). ``rtol`` and ``max_iterations`` default to
    the settings'; ``stall`` > 0 stops when the residual has not halved over that many
    iterations. The accepted line-search steps are appended to ``alphas``."""
    rtol = settings.rtol if rtol is None else rtol
    max_iterations = settings.max_iterations if max_iterations is None else max_iterations
    system.set_factor(load, load_factor)
    reference = system.external_norm()
    if restart:
        system.start_from_converged()
    else:
        system.update(mode)
    norm = system.assemble_residual()
    norms = [norm]
    for iteration in range(max_iterations + 1):
        stop = stop_reason(norm, norms, iteration, reference, settings.atol, rtol, max_iterations, stall)
        if stop is not None:
            return NewtonResult(stop == "converged", iteration, norms, stop)
        # (set on every iteration, so that a later call without the shift does not inherit one)
        system.jacobian_shift = settings.jacobian_shift * norm / reference if reference > 0.0 else 0.0
        system.assemble_jacobian()
        solved = system.solve_linear()
        if not solved and settings.apex_tangent == "on-failure" and not mode.apex_jacobian_stiffness:
            # (a zero tangent at apex points can make J singular: the same system with
            # apex_jacobian_stiffness C there, for the rest of this attempt; R is unchanged)
            mode = dataclasses.replace(mode, apex_jacobian_stiffness=settings.apex_jacobian_stiffness)
            system.update(mode)
            system.assemble_residual()
            system.assemble_jacobian()
            solved = system.solve_linear()
        if not solved:
            return NewtonResult(False, iteration, norms, "linear solve failed (singular or ill-conditioned tangent)")
        norm, alpha = line_search(system, mode, norm, settings.line_search_max)
        if alphas is not None:
            alphas.append(alpha)
        norms.append(norm)
    raise AssertionError("unreachable: the last iteration always returns")


def stop_reason(norm, norms, iteration, reference, atol, rtol, max_iterations, stall) -> str | None:
    """Why Newton stops at this iteration ("converged" or a failure), or None to go on."""
    if not math.isfinite(norm):
        return "non-finite residual"
    if norm <= atol + rtol * reference:
        return "converged"
    if iteration == max_iterations:
        return f"no convergence in {max_iterations} iterations"
    if iteration >= 6 and norm > 1e3 * min(norms):
        return "residual diverging"
    if stall and iteration >= stall and norm > 0.5 * norms[-1 - stall]:
        return f"stalled (residual not halved in {stall} iterations)"
    return None
