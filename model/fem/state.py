"""The material state at the quadrature points: the converged state, the current trial
state of a Newton iterate, commit (trial -> converged) and restore (converged -> trial).

Tension positive; stress and strain 4-vectors as in ``material.py``; every array is
(cells, points, ...) over the local (owned and ghost) cells. The converged state holds
what the next load step starts from: stress sigma_n, total strain eps_n, accumulated
plastic strain, its equivalent measure, which points are plastic, the consistent tangent
of the converged state (the first Jacobian of the next step) and which points carry
placed material (all of them, unless the body is built in layers).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from model.constitutive.material import ELASTIC, ReturnResult, equivalent_plastic_strain
from model.fem.update import UpdateMode


@dataclasses.dataclass
class MaterialState:
    """The converged state (arrays owned by this object; commit writes copies)."""
    stress: np.ndarray             # (cells, points, 4)   sigma_n
    strain: np.ndarray             # (cells, points, 4)   eps_n (total)
    plastic_strain: np.ndarray     # (cells, points, 4)   accumulated plastic strain
    plastic_strain_eq: np.ndarray  # (cells, points)      equivalent plastic strain
    plastic: np.ndarray            # (cells, points) bool at yield in the last committed update
    tangent: np.ndarray            # (cells, points, 4, 4) consistent tangent of the state
    placed: np.ndarray             # (cells, points) bool material present

    #: the fields a stored state carries (``stored_state.py``), by their solver names
    STORED = {"stress_n": "stress", "strain_n": "strain", "plastic_strain": "plastic_strain",
              "plastic_strain_eq": "plastic_strain_eq", "plastic_n": "plastic", "tangent_n": "tangent"}

    @classmethod
    def unloaded(cls, shape: tuple, stiffness: np.ndarray, placed: bool) -> "MaterialState":
        """Zero stress and strain, elastic tangent C at every point of ``shape`` (cells, points)."""
        vec = shape + (4,)
        return cls(stress=np.zeros(vec), strain=np.zeros(vec), plastic_strain=np.zeros(vec),
                   plastic_strain_eq=np.zeros(shape), plastic=np.zeros(shape, dtype=bool),
                   tangent=np.broadcast_to(stiffness, vec + (4,)).copy(), placed=np.full(shape, placed))

    def commit(self, trial: "TrialState") -> None:
        """Accept ``trial`` (its tangent completed): the plastic strain increment of its
        return is accumulated, and strain, stress and tangent become copies of the trial's."""
        result = trial.result
        if result is not None:
            dp = result.plastic_strain_increment.reshape(self.stress.shape)
            self.plastic_strain += dp
            self.plastic_strain_eq = equivalent_plastic_strain(
                self.plastic_strain.reshape(-1, 4)).reshape(self.plastic_strain_eq.shape)
            self.plastic = (result.return_type != ELASTIC).reshape(self.plastic.shape)
        self.strain = np.array(trial.strain)
        self.stress = np.array(trial.stress)
        self.tangent = np.array(trial.tangent)


@dataclasses.dataclass
class TrialState:
    """The state of the current iterate: strain, stress, tangent (None until completed:
    a line-search trial evaluates the stress only), the return-map result it came from
    (None for an elastic or restored state) and the update mode that produced it (needed
    to complete the tangent the same way)."""
    strain: np.ndarray
    stress: np.ndarray
    tangent: np.ndarray | None
    result: ReturnResult | None = None
    mode: UpdateMode | None = None

    @classmethod
    def converged(cls, state: MaterialState) -> "TrialState":
        """The converged state itself as the iterate (u = u_n): its stress and tangent."""
        return cls(strain=state.strain, stress=state.stress, tangent=state.tangent)
