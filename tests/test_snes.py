"""Newton through PETSc SNES (``solver.nonlinear_solver = "snes"``) on coarse piles.

The named configuration (newtonls, line search basic with the project's backtracking as
the pre-check) must make the same iterations as the project's own loop and reach the same
state bit for bit (in serial: parallel MUMPS itself is not reproducible in the last bits); a PETSc line search from ``petsc_options`` is another path to the
same (unique, associated-flow) solution, to the solver tolerance; bad options are refused
before any computation.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import COARSE


#: today's configuration of the project's loop, the one the named SNES configuration reproduces
#: (the pile scenes default to the strategies of bench/strategies.py: factorisation reuse, the
#: merit line search and the scaled start, which are the loop's own)
TODAY = {"linear_solver": "mumps", "line_search": "residual", "homogeneous_scaling": False,
         "apex_tangent": "never", "blr_tolerance": 0.0}

_MESHES = {}


def _solve(scene, *overrides, **settings):
    """A coarse solve; the mesh is read once per scene and overrides (one partition under
    MPI, so that two solves compare point by point)."""
    from meshes.pile import pile_msh_path
    from model.fem import ElastoplasticSolver
    from model.fem import compat as fc
    from model.runs.pile_problem import problem_from_scene
    from model.scenes.load import load_scene

    problem = problem_from_scene(load_scene(scene, COARSE + list(overrides)))
    key = (scene, overrides)
    if key not in _MESHES:
        _MESHES[key] = fc.mesh_from_msh(pile_msh_path(problem.mesh_spec))
    domain, _, facet_tags = _MESHES[key]
    solver = ElastoplasticSolver(domain, facet_tags, problem.material, list(problem.supports),
                                 unit_weight=problem.unit_weight, degree=problem.degree,
                                 settings=dataclasses.replace(problem.newton, **{**TODAY, **settings}))
    solver.solve(problem.steps)
    return solver


def _without_norms(stages):
    return [{k: v for k, v in st.items() if k not in ("residual_norms", "first_attempt")} for st in stages]


@pytest.mark.parametrize("scene, overrides", [("at-repose", ()), ("below-repose", ("material.cohesion=0.05",)),
                                              ("below-repose", ("material.dilatancy_deg=5",
                                                                "solver.dilatancy_continuation=always")),
                                              ("below-repose", ("material.dilatancy_deg=0",
                                                                "solver.viscous_continuation=always"))])
def test_snes_named_configuration_reproduces_the_project_loop(scene, overrides):
    loop = _solve(scene, *overrides)
    snes = _solve(scene, *overrides, nonlinear_solver="snes")
    assert [s.iterations for s in snes.steps] == [s.iterations for s in loop.steps]
    assert [s.converged for s in snes.steps] == [s.converged for s in loop.steps]
    assert [_without_norms(s.stages) for s in snes.steps] == [_without_norms(s.stages) for s in loop.steps]
    assert snes.line_search_steps == loop.line_search_steps
    if loop.comm.size == 1:
        # bit for bit: the same arithmetic, the backtracking included
        assert [s.residual_norms for s in snes.steps] == [s.residual_norms for s in loop.steps]
        assert np.array_equal(snes.stress_n, loop.stress_n) and np.array_equal(snes.u.x.array, loop.u.x.array)
    else:   # parallel MUMPS is not reproducible in the last bits (two runs of the loop differ)
        assert np.abs(snes.stress_n - loop.stress_n).max() <= 1e-10 * np.abs(loop.stress_n).max()
    # the cost per iteration is the loop's: no residual evaluated twice
    assert snes.counters.residual_assemblies == loop.counters.residual_assemblies


def test_a_petsc_line_search_reaches_the_same_solution():
    loop = _solve("at-repose")
    bt = _solve("at-repose", nonlinear_solver="snes", petsc_options={"snes_linesearch_type": "bt"})
    assert all(s.converged for s in bt.steps[-1:]) and bt.reached_load_factor == 1.0
    assert bt.line_search_steps == []   # PETSc's line search, not the project's pre-check
    assert bt.steps[-1].residual_norms[-1] <= 1e-10 * bt.external_unit_norm + 1e-13
    # associated flow: the discrete solution is unique; both paths end on it to the tolerance
    scale = np.abs(loop.stress_n).max()
    assert np.abs(bt.stress_n - loop.stress_n).max() <= 1e-7 * scale


@pytest.mark.parametrize("options, match", [({"snes_linesearch_typ e": "bt"}, "petsc option"),
                                            ({"foo_bar": 1}, "petsc option"),
                                            ({"ksp_rtol": float("nan")}, "not a string")])
def test_bad_petsc_options_are_refused(options, match):
    from model.fem import NewtonSettings
    with pytest.raises(ValueError, match=match):
        NewtonSettings(nonlinear_solver="snes", petsc_options=options)
    with pytest.raises(ValueError, match="nonlinear_solver"):
        NewtonSettings(nonlinear_solver="petsc")


def test_scene_petsc_options_need_snes():
    from model.scenes.load import load_scene
    from model.scenes.schema import SceneError
    with pytest.raises(SceneError, match="nonlinear_solver = 'snes'"):
        load_scene("at-repose", ['solver.petsc_options={snes_linesearch_type="bt"}'])
    with pytest.raises(SceneError, match="petsc_options"):
        load_scene("at-repose", ["solver.nonlinear_solver=snes", "solver.linear_solver=mumps",
                                 "solver.petsc_options={foo=1}"])
    with pytest.raises(SceneError, match="mumps-reuse"):   # (the loop's own linear solver)
        load_scene("at-repose", ["solver.nonlinear_solver=snes", "solver.linear_solver=mumps-reuse"])
    with pytest.raises(SceneError, match="jacobian_shift"):   # (the loop's own Levenberg-Marquardt shift)
        load_scene("at-repose", ["solver.nonlinear_solver=snes", "solver.linear_solver=mumps",
                                 "solver.jacobian_shift=0.01"])
    scene = load_scene("at-repose", ["solver.nonlinear_solver=snes", "solver.linear_solver=mumps",
                                     'solver.petsc_options={"-snes_linesearch_type"="bt"}'])
    from model.runs.pile_problem import problem_from_scene
    newton = problem_from_scene(scene).newton
    assert newton.nonlinear_solver == "snes" and newton.petsc_options == {"snes_linesearch_type": "bt"}


def test_the_scene_schema_and_the_solver_agree_on_the_choices():
    """model.scenes cannot import model.fem (layers): its copies of the choices must agree."""
    from model.fem import newton
    from model.scenes import schema
    assert schema.NONLINEAR_SOLVERS == newton.NONLINEAR_SOLVERS
    assert schema.PETSC_OPTION_PREFIXES == newton.OPTION_PREFIXES


def test_snes_stops_where_the_loop_stops_with_the_same_reason():
    """A cohesionless pile on a frictionless base has no static state: both drivers stop
    at the first step, with the same one-line reason (every attempt named)."""
    from model.fem import SolveFailed
    messages = []
    for driver in ("newton", "snes"):
        with pytest.raises(SolveFailed) as info:
            _solve("below-repose", "base.condition=frictionless", "solver.max_iterations=15",
                   nonlinear_solver=driver)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "step cuts cannot help" in messages[1]


def test_snes_pours_in_layers_like_the_loop(run_scene_coarse):
    """A layered pour (MUMPS with null-pivot detection, the probe factor ramping each
    layer) through SNES: the same iterations and the same stresses as the loop."""
    pour = ['effects=["gravity", "plasticity", "construction"]', "construction.mode=layers", "construction.layers=2",
            "outputs.fields=false", "outputs.wedge=false",
            *(f"solver.{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in TODAY.items())]
    loop = run_scene_coarse("at-repose", *pour)
    snes = run_scene_coarse("at-repose", *pour, "solver.nonlinear_solver=snes")
    assert loop.summary["converged"] and snes.summary["converged"]
    assert [s["iterations"] for s in snes.summary["steps"]] == [s["iterations"] for s in loop.summary["steps"]]
    scale = np.abs(loop.qp["stress"]).max()
    assert np.abs(snes.qp["stress"] - loop.qp["stress"]).max() <= 1e-10 * scale
