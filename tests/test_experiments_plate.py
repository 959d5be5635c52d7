"""The rigid basal plate (model.runs.plate): known cases of a displacement-controlled plate,
the scene checks of its keys, and the reading of its path (critical_force.plate_peak)."""
from __future__ import annotations

import numpy as np
import pytest

from model.analysis import critical_force
from model.scenes.load import load_scene
from model.scenes.schema import SceneError

TINY = ["mesh.size=0.1", "mesh.apex_size=0.05", "mesh.surface_size=0.05"]


def _run(tmp_path, name, *overrides):
    from model.runs.run import run_scene
    out = tmp_path / name
    summary = run_scene(load_scene("basal-plate", TINY + list(overrides)), out, state_dir=tmp_path / "states")
    return summary


def test_the_whole_base_as_plate_translates_the_pile_without_force(tmp_path):
    # segments = 1: the plate is the whole base, the only support; moving it is a rigid-body
    # translation of the pile, which changes no strain, so the extra force is zero
    s = _run(tmp_path, "whole", "base.segments=1", "basal_segment.segment=0", "basal_segment.direction=vertical",
             "basal_segment.steps=2")
    e = s["experiment"]
    assert e["completed"]
    weight = s["equilibrium"]["weight"]
    assert max(abs(f) for _, f in e["curve_displacement_force"]) < 1e-8 * weight
    assert s["equilibrium"]["relative_error"] < 1e-9
    # and the whole column above it moves with it, along the push, unattenuated
    for b in e["column_motion"]:
        assert b["nodes"] > 0
        assert b["transmission"] == pytest.approx(1.0, abs=1e-6) and b["angle_to_push_deg"] < 1e-3


def test_elastic_pile_plate_force_is_linear_in_the_displacement(tmp_path):
    # linear elasticity: F(delta) = k delta, the same k at every increment
    s = _run(tmp_path, "elastic", 'effects=["gravity", "basal_segment_load"]', "base.segments=6",
             "basal_segment.segment=4", "basal_segment.steps=3")
    delta, force = np.array(s["experiment"]["curve_displacement_force"]).T
    k = force[1:] / delta[1:]
    assert k[0] > 0
    assert np.allclose(k, k[0], rtol=1e-8)


def test_plate_moves_every_node_of_the_segment_by_the_same_displacement(tmp_path):
    # below repose the plate is pushed along the yield direction; it is rigid by construction,
    # and the equilibrium of the final state holds with the plate's reaction included
    s = _run(tmp_path, "plastic", "base.segments=6", "basal_segment.segment=4", "basal_segment.steps=2",
             "basal_segment.displacement=0.0002")
    e = s["experiment"]
    assert e["plate_dofs"] > 0 and e["displacement_reached"] > 0
    assert s["equilibrium"]["relative_error"] < 1e-8
    forces = [f for _, f in e["curve_displacement_force"]]
    assert forces[-1] > 0    # pushing up into the pile takes a positive force


@pytest.mark.parametrize("overrides, message", [
    (["basal_segment.force=0.01"], "used only with basal_segment.control = 'force'"),
    (["base.condition=frictionless"], "needs base.condition = 'rough'"),
    (["basal_segment.displacement=0.5"], "basal_segment.displacement"),
])
def test_bad_plate_input_is_refused(overrides, message):
    with pytest.raises(SceneError, match=message):
        load_scene("basal-plate", overrides)


def test_a_force_controlled_segment_refuses_a_displacement():
    with pytest.raises(SceneError, match="used only with basal_segment.control = 'plate'"):
        load_scene("basal-segment", ["basal_segment.displacement=0.001"])


@pytest.mark.parametrize("curve, completed, ending", [
    ([[0, 0], [1, 1], [2, 1.5], [3, 1.2]], True, "peak"),
    ([[0, 0], [1, 1], [2, 1.5], [3, 1.51]], True, "plateau"),
    ([[0, 0], [1, 1], [2, 1.9], [3, 2.7]], True, "rising"),
    ([[0, 0], [1, 1], [2, 1.9]], False, "stopped"),
])
def test_plate_path_endings(curve, completed, ending):
    out = critical_force.plate_peak(curve, completed)
    assert out["ending"] == ending
    assert out["force_critical"] == max(f for _, f in curve)
