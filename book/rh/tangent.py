"""Chapter 2's check of the consistent tangent of the return map against central finite
differences, over random trial strains (the model's ``tangent_check``)."""
from __future__ import annotations

from model.constitutive.tangent_check import tangent_errors as fd_tangent_errors

__all__ = ["fd_tangent_errors"]
