"""The linear solver of each Newton iteration: J du = -R, one PETSc KSP.

``mumps`` / ``petsc-lu``: a direct LU (MUMPS or PETSc's own), KSP "preonly". A layered
build lets MUMPS detect null pivots (ICNTL(24)): cells of a freshly placed layer next to
the filler can have every point at the cone apex (zero tangent); the residual test still
decides what is accepted. ``gmres-gamg``: GMRES preconditioned by algebraic multigrid
(the non-associated tangent is non-symmetric: GMRES, never CG).

The factorisation runs in ``KSP.setUp`` (timer "factorisation"), the triangular solves in
``KSP.solve`` (timer "linear_solve_calls"). A failed factorisation (e.g. MUMPS on a
singular tangent, a mechanism) is a failed iteration, not an exception: the KSP is
rebuilt, since PETSc leaves the PC in an error state. ``history`` records (Krylov
iterations, converged reason) of every solve (-99: failed, KSP rebuilt).
"""
from __future__ import annotations

import numpy as np
from petsc4py import PETSc

from model.fem.timing import Timings, timed

#: the linear solvers a scene may name (``solver.linear_solver``)
LINEAR_SOLVERS = ("mumps", "petsc-lu", "gmres-gamg")
FAILED = -99


def configure_ksp(ksp, kind: str, null_pivots: bool) -> None:
    """Set ``ksp`` up as the linear solver ``kind`` (one of :data:`LINEAR_SOLVERS`)."""
    if kind not in LINEAR_SOLVERS:
        raise ValueError(f"unknown linear solver {kind!r}")
    pc = ksp.getPC()
    if kind in ("mumps", "petsc-lu"):
        ksp.setType("preonly")
        pc.setType("lu")
        if kind == "mumps":
            pc.setFactorSolverType("mumps")
            if null_pivots:
                pc.setFactorSetUpSolverType()
                factor = pc.getFactorMatrix()
                factor.setMumpsIcntl(24, 1)
                factor.setMumpsCntl(3, 1e-10)
    else:
        ksp.setType("gmres")
        ksp.setTolerances(rtol=1e-12, atol=1e-30, max_it=2000)
        pc.setType("gamg")


class LinearSolver:
    """``solve(A, b, du)``: du = A^-1 b, True when it succeeded with a finite result."""

    def __init__(self, comm, A, kind: str, null_pivots: bool, timings: Timings):
        self.comm, self.A, self.kind, self.null_pivots, self.timings = comm, A, kind, null_pivots, timings
        self.history: list[tuple[int, int]] = []
        self._iterations = 0
        self.ksp = self._make_ksp()

    def _make_ksp(self):
        ksp = PETSc.KSP().create(self.comm)
        ksp.setOperators(self.A)
        configure_ksp(ksp, self.kind, self.null_pivots)
        ksp.setMonitor(lambda _ksp, it, _rnorm: setattr(self, "_iterations", it))
        return ksp

    def solve(self, A, b, du) -> bool:
        with timed("linear_solve_calls", self.timings, "linear_solve"):
            self.ksp.setOperators(A)
            self._iterations = 0
            try:
                with timed("factorisation"):
                    self.ksp.setUp()
                self.ksp.solve(b, du)
            except PETSc.Error:
                self.ksp.destroy()
                self.ksp = self._make_ksp()
                self.history.append((self._iterations, FAILED))
                return False
            reason = self.ksp.getConvergedReason()
            self.history.append((self._iterations, int(reason)))
            return reason > 0 and bool(np.all(np.isfinite(du.array_r)))

    def destroy(self) -> None:
        self.ksp.destroy()
