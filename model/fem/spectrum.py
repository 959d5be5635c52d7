"""The softest modes of the tangent at a state: the smallest eigenvalues of

    K_t v = lambda K_e v,

K_t the Jacobian of the solver's current state (its consistent tangent, with the apex
stiffness of the state's update mode), K_e the elastic stiffness matrix (C at every
point), both with identity rows at the supports. lambda = v.K_t v / v.K_e v is the energy
a displacement mode v costs under the tangent as a share of what it costs elastically: 1
for an elastic body (and for every mode of the support rows), lambda < 1 where the mode
strains plastic points, lambda -> 0 for a mechanism, a mode whose plastic strain does no
work. Newton's rate at a root depends on the smallest lambda: as it tends to 0 the
root tends to a singular one, where Newton converges only linearly.

The softest mode is described by where its displacement is largest (the mean position of
the ``PEAK_NODES`` nodes of largest |v|, FE frame) and the direction of v there (its angle
from the x axis, folded into [0, 90] degrees: 0 is horizontal, 90 vertical).

Eigenvalues by SLEPc (generalised Hermitian problem, shift-and-invert about 0 with a MUMPS
LU of K_t); the solver's matrices are left as they were.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from petsc4py import PETSc

import model.fem.compat as fc

#: the nodes of largest |v| whose mean position is the softest mode's location
PEAK_NODES = 20


@dataclasses.dataclass(frozen=True)
class SoftModes:
    """The ``eigenvalues`` (ascending) of K_t v = lambda K_e v nearest 0, and of the
    softest mode the location (x, y) of its largest displacement and the angle of that
    displacement from the x axis, in [0, 90] degrees."""
    eigenvalues: tuple
    peak_at: tuple
    peak_angle_deg: float

    def as_dict(self) -> dict:
        return {"eigenvalues": list(self.eigenvalues), "peak_at": list(self.peak_at),
                "peak_angle_deg": self.peak_angle_deg}


def softest_modes(solver, count: int = 4) -> SoftModes:
    """The ``count`` smallest eigenvalues of K_t v = lambda K_e v at ``solver``'s current
    state (module docstring). ValueError for count < 1, an elastic-only solver or a
    non-symmetric tangent (psi < phi: the generalised Hermitian problem does not apply)."""
    if count < 1:
        raise ValueError(f"softest_modes: count must be >= 1, got {count}")
    if solver.elastic_only:
        raise ValueError("softest_modes: an elastic-only solver has K_t = K_e (every eigenvalue is 1)")
    material = solver.material
    if material.dilatancy_deg != material.friction_deg:
        raise ValueError(f"softest_modes: psi ({material.dilatancy_deg}) < phi ({material.friction_deg}) makes the "
                         "tangent non-symmetric; the eigenproblem here is the symmetric one")
    from slepc4py import SLEPc

    tangent = solver.assembled_tangent().copy()
    elastic = solver.elastic_matrix()
    eps = SLEPc.EPS().create(solver.comm)
    eps.setOperators(tangent, elastic)
    eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
    eps.setDimensions(nev=count)
    eps.setTarget(0.0)
    eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
    eps.setTolerances(tol=1e-8, max_it=200)
    st = eps.getST()
    st.setType(SLEPc.ST.Type.SINVERT)
    ksp = st.getKSP()
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    eps.solve()
    found = eps.getConverged()
    if found < 1:
        eps.destroy()
        tangent.destroy()
        raise RuntimeError("softest_modes: SLEPc found no eigenpair")
    vector = tangent.createVecRight()
    pairs = []
    for i in range(found):
        pairs.append((eps.getEigenpair(i).real, i))
    pairs.sort()
    eps.getEigenpair(pairs[0][1], vector)
    peak_at, angle = _peak(solver, vector)
    eps.destroy()
    tangent.destroy()
    vector.destroy()
    return SoftModes(tuple(float(v) for v, _ in pairs[:count]), peak_at, angle)


def _peak(solver, vector) -> tuple[tuple, float]:
    """Mean position of the PEAK_NODES nodes of largest |v| (over all ranks) and the
    angle from the x axis of the mean of v / |v| there (sign-aligned first)."""
    owned = fc.num_owned_dofs(solver.V) // 2
    values = vector.getArray(readonly=True).reshape(-1, 2)[:owned]
    nodes = fc.node_coordinates(solver.V)[:owned]
    size = np.linalg.norm(values, axis=1)
    local = np.argsort(size)[-PEAK_NODES:]
    rows = np.column_stack([size[local], nodes[local], values[local]])
    rows = np.concatenate(solver.comm.allgather(rows))
    rows = rows[np.argsort(rows[:, 0])[-PEAK_NODES:]]
    directions = rows[:, 3:5] / rows[:, :1]
    directions *= np.sign(directions @ directions[-1])[:, None]   # (v and -v are the same mode)
    mean = directions.mean(axis=0)
    angle = math.degrees(math.atan2(abs(mean[1]), abs(mean[0])))
    return (float(rows[:, 1].mean()), float(rows[:, 2].mean())), float(angle)
