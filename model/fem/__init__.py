"""The finite-element solver (dolfinx 0.5 through ``compat``): quadrature fields, material
state, constitutive-update variants, the discrete problem, the linear solver, Newton,
continuations, load stepping, construction in layers, stored states.

The public API is re-exported here; ``solver.ElastoplasticSolver`` is the facade that
ties the rooms together (see its module docstring for the map of the rooms)."""
from model.fem.construction import SOFT_FILLER
from model.fem.newton import NewtonResult, NewtonSettings
from model.fem.problem import DirichletSpec, PrescribedDisplacement, ProbeLoad
from model.fem.quadrature import quadrature_degree_for
from model.fem.solver import ElastoplasticSolver
from model.fem.stepping import SolveFailed, StepRecord
from model.fem.timing import TIMERS, Counters, Timings, timer_totals
from model.fem.update import UpdateMode

__all__ = ["ElastoplasticSolver", "NewtonSettings", "NewtonResult", "DirichletSpec", "ProbeLoad",
           "PrescribedDisplacement", "SolveFailed",
           "StepRecord", "UpdateMode", "quadrature_degree_for", "SOFT_FILLER", "TIMERS", "Timings", "Counters",
           "timer_totals"]
