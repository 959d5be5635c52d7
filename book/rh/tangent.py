"""Chapter 2's check of the consistent tangent of the return map against central finite
differences, over random trial strains."""
from __future__ import annotations

import numpy as np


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
