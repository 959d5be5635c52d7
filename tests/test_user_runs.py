"""What a user of the CLI sees when a run stops, is interrupted, or cannot write: the
summary agrees with itself, the exit code and the one line follow it, and a pour's
fields.xdmf leaves the material not yet placed blank (read back with VTK's
vtkXdmfReader, as ParaView reads it).

Expected values are facts of the runs' definitions: a pour of N layers that stopped at
layer k with weight factor f has progress (k - 1 + f) / N; the steps of a pour are its
layers' steps; the weight of a switch-on pile at load factor lambda is lambda times its
area H^2 / tan(theta) (whole pile, unit weight 1); a signal's exit code is 128 + its
number.
"""
from __future__ import annotations

import json
import math
import os
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent
POUR = ['effects=["gravity","plasticity","construction"]', "construction.mode=layers"]
#: a cohesive pile steeper than its friction angle: it stands while small and fails as it
#: grows (its critical height scales with c / rho g), so a pour stops after some layers
#: and a switch-on ramp stops part of the way
STEEP_COHESIVE = ["geometry.slope_deg=40", "material.cohesion=0.01", "mesh.refine=0.5"]


def sandpile(*args, env_extra=None, cwd=None, **popen):
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", **(env_extra or {})}
    return subprocess.run([sys.executable, "-m", "model", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=900, **popen)


def with_sets(*overrides):
    return [a for o in overrides for a in ("--set", o)]


def brief_of(result) -> dict:
    return json.loads(result.stdout.strip().splitlines()[-1])


def one_error_line(result) -> str:
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, result.stderr[-3000:]
    return errors[0]


# ------------------------------------------------------------------ a pour that stops
@pytest.fixture(scope="module")
def stopped_pour(tmp_path_factory):
    out = tmp_path_factory.mktemp("pour") / "out"
    result = sandpile("run", "below-repose", *with_sets(*POUR, "construction.layers=10", *STEEP_COHESIVE),
                      "--out", str(out), env_extra={"SANDPILE_CACHE_DIR": str(out.parent / "cache")})
    return result, out, json.loads((out / "summary.json").read_text())


def test_a_stopped_pour_exits_1_with_one_error_line_naming_the_layer(stopped_pour):
    result, out, summary = stopped_pour
    assert result.returncode == 1
    line = one_error_line(result)
    k = summary["construction"]["layer_in_progress"]
    assert line.startswith(f"error: layer {k}/10 ")
    brief = brief_of(result)
    assert brief["converged"] is False and brief["layers_placed"] == summary["construction"]["layers_placed"]
    assert brief["load_factor_reached"] == summary["load_factor_reached"]


def test_a_stopped_pour_summary_agrees_with_itself(stopped_pour):
    _, _, summary = stopped_pour
    construction = summary["construction"]
    placed, k, f = construction["layers_placed"], construction["layer_in_progress"], \
        construction["layer_load_factor_reached"]
    assert summary["converged"] is False and 1 <= placed < 10 and k == placed + 1 and 0.0 <= f < 1.0
    assert construction["layers_planned"] == 10 and len(construction["layers"]) == placed
    assert summary["load_factor_reached"] == pytest.approx((placed + f) / 10, abs=1e-15)
    assert summary["failure"]["load_factor_reached"] == summary["load_factor_reached"]
    assert summary["failure"]["layer"] == k
    # every step ramped a layer's weight, layer by layer, in order, the last ones layer k's
    layers_of_steps = [step["layer"] for step in summary["steps"]]
    assert all(step["load"] == "layer" for step in summary["steps"])
    assert layers_of_steps == sorted(layers_of_steps) and layers_of_steps[-1] == k
    assert set(layers_of_steps) == set(range(1, k + 1))
    # f is the weight factor of layer k's last converged step (0 when none converged)
    done = [step["load_factor"] for step in summary["steps"] if step["layer"] == k and step["converged"]]
    assert f == (done[-1] if done else 0.0)
    # the equilibrium check is made on a converged state, and says which; its weight is
    # that of the similar piles placed (heights k/N on the conforming mesh, area h^2 / tan)
    check = summary["equilibrium"]
    cot = 1.0 / math.tan(math.radians(40.0))
    if f == 0.0:
        assert check["state"] == f"the converged state after layer {placed}/10"
        weight = (placed / 10) ** 2 * cot
    else:
        assert f"layer {k}/10" in check["state"]
        weight = ((placed / 10) ** 2 + f * ((k / 10) ** 2 - (placed / 10) ** 2)) * cot
    assert check["weight"] == pytest.approx(weight, rel=1e-9)
    assert check["relative_error"] < 1e-8


def test_a_stopped_pour_fields_leave_unplaced_cells_blank(stopped_pour):
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy
    _, out, summary = stopped_pour
    reader = vtk.vtkXdmfReader()
    reader.SetFileName(str(out / "fields.xdmf"))
    reader.UpdateInformation()
    times = list(reader.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()))
    # one snapshot per finished layer, time = the layer index
    assert times == [float(k) for k in range(1, summary["construction"]["layers_placed"] + 1)]
    reader.UpdateTimeStep(times[0])
    grid = reader.GetOutputDataObject(0)
    cells = grid.GetCellData()
    values = {cells.GetArrayName(i): vtk_to_numpy(cells.GetArray(i)) for i in range(cells.GetNumberOfArrays())}
    placed = values.pop("placed")
    assert set(np.unique(placed)) <= {0.0, 1.0} and 0 < placed.sum() < len(placed)
    for name, field in values.items():
        assert np.all(np.isnan(field[placed == 0])), name
        assert np.all(np.isfinite(field[placed == 1])), name
    points = grid.GetPointData()
    displacement = vtk_to_numpy(points.GetArray("displacement"))
    assert np.isnan(displacement).any() and np.isfinite(displacement).any()


# --------------------------------------------------------- a switch-on ramp that stops
def test_a_stopped_switch_on_summary_agrees_with_itself(tmp_path):
    out = tmp_path / "out"
    result = sandpile("run", "at-repose", *with_sets(*STEEP_COHESIVE, "loading.steps=10", "solver.max_step_cuts=2"),
                      "--out", str(out), env_extra={"SANDPILE_CACHE_DIR": str(tmp_path / "cache")})
    assert result.returncode == 1
    line = one_error_line(result)
    summary = json.loads((out / "summary.json").read_text())
    reached = summary["load_factor_reached"]
    converged_steps = [s["load_factor"] for s in summary["steps"] if s["converged"]]
    assert 0 < reached < 1 and reached == converged_steps[-1] == summary["failure"]["load_factor_reached"]
    assert f"last converged load factor {reached:.6g}" in line
    assert summary["construction"] is None and summary["interrupted"] is None
    check = summary["equilibrium"]
    assert check["state"] == f"the last converged state, at load factor {reached:.4g}"
    area = 1.0 / math.tan(math.radians(40.0))   # whole pile, H = 1
    assert check["weight"] == pytest.approx(reached * area, rel=1e-9)
    assert check["relative_error"] < 1e-8
    assert summary["wedge"] == {"skipped": "the solve did not reach the full load"}


# ------------------------------------------------------------------------- interrupts
@pytest.mark.parametrize("signum, code, name", [(signal.SIGINT, 130, "SIGINT"), (signal.SIGTERM, 143, "SIGTERM")])
def test_an_interrupted_pour_says_where_and_the_next_run_works(tmp_path, signum, code, name):
    out = tmp_path / "out"
    args = ["run", "below-repose", *with_sets(*POUR, "construction.layers=40", "mesh.refine=0.5"), "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1", "SANDPILE_CACHE_DIR": str(tmp_path / "c")}
    process = subprocess.Popen([sys.executable, "-m", "model", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, env=env)
    seen = []
    for line in process.stdout:     # wait until three layers are placed
        seen.append(line)
        if line.startswith("layer 3/40"):
            break
    process.send_signal(signum)
    rest, stderr = process.communicate(timeout=300)
    assert process.returncode == code, stderr
    assert "Traceback" not in stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"interrupted ({name}) at layer "), stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False and summary["interrupted"]["signal"] == name
    placed = summary["construction"]["layers_placed"]
    assert 3 <= placed < 40 and f"({placed} layers placed)" in lines[0]
    assert summary["equilibrium"]["relative_error"] < 1e-8
    assert all(step["load"] == "layer" and 1 <= step["layer"] <= placed + 1 for step in summary["steps"])
    # the next identical run replaces that folder and finishes
    again = sandpile(*args, "--quiet", env_extra={"SANDPILE_CACHE_DIR": str(tmp_path / "c")})
    assert again.returncode == 0, again.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is True and summary["interrupted"] is None
    assert summary["construction"]["layers_placed"] == 40
    # the whole pile's weight: its area H^2 / tan(20 deg) (unit weight 1)
    assert summary["equilibrium"]["weight"] == pytest.approx(1.0 / math.tan(math.radians(20.0)), rel=1e-9)


# ------------------------------------------------------------- output folders, briefs
@pytest.mark.parametrize("check", [True, False])
def test_an_out_folder_that_cannot_be_written_is_refused_before_computing(tmp_path, check):
    out = "/sys/sandpile-test-out/run"     # sysfs: no folder can be made there, even by root
    result = sandpile("run", "below-repose", "--out", out, *(["--check"] if check else []),
                      env_extra={"SANDPILE_CACHE_DIR": str(tmp_path / "cache")})
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert result.stderr.startswith(f"error: --out {out}: cannot create and write a folder in /sys")
    assert not (tmp_path / "cache").exists()   # nothing was meshed


def test_quiet_prints_only_the_json_brief(tmp_path):
    out = tmp_path / "out"
    result = sandpile("run", "below-repose", "--set", "mesh.refine=0.4", "--quiet", "--out", str(out),
                      env_extra={"SANDPILE_CACHE_DIR": str(tmp_path / "cache")})
    assert result.returncode == 0
    brief = json.loads(result.stdout)        # the whole of stdout
    assert brief["converged"] is True and brief["out"] == str(out)
    assert result.stderr == ""


def test_version_names_the_code_version_and_the_commit():
    from model.core.provenance import code_version, git_commit
    result = sandpile("--version")
    assert result.returncode == 0
    assert f"code {code_version()}" in result.stdout
    commit = git_commit()["commit"]
    assert commit is None or f"git {commit}" in result.stdout


def test_a_misspelt_scene_name_gets_did_you_mean():
    result = sandpile("run", "below-repos", "--check")
    assert result.returncode == 2
    assert one_error_line(result).startswith("error: unknown scene 'below-repos' (did you mean 'below-repose'?)")


@pytest.mark.parametrize("value", ["0", "-1", "abc", "nan", "inf"])
def test_a_bad_mesh_scale_is_refused(value, tmp_path):
    result = sandpile("run", "below-repose", "--check", env_extra={"SANDPILE_MESH_SCALE": value},
                      cwd=tmp_path)
    assert result.returncode == 2
    assert one_error_line(result).startswith(f"error: SANDPILE_MESH_SCALE={value!r}")


def test_the_mesh_scale_divides_the_refinement(tmp_path):
    from model.api import user_scene
    os.environ["SANDPILE_MESH_SCALE"] = "4"
    try:
        scene = user_scene("below-repose", ["mesh.refine=2"])
    finally:
        del os.environ["SANDPILE_MESH_SCALE"]
    assert scene["mesh"]["refine"] == 0.5


# ---------------------------------------------------------------- the Python entry point
def test_model_run_refuses_bad_input_before_computing(tmp_path):
    from model import run
    from model.scenes.schema import SceneError
    with pytest.raises(SceneError, match="did you mean 'refine'"):
        run("below-repose", out=tmp_path / "out", **{"mesh.refin": 0.5})
    with pytest.raises(SceneError, match="a typed Scene is already resolved"):
        from model.scenes.typed import load_typed_scene
        run(load_typed_scene("below-repose"), **{"mesh.refine": 0.5})
    assert not (tmp_path / "out").exists()


def test_override_values_become_toml_texts():
    from model.api import override_texts
    assert override_texts({"mesh.refine": 0.5, "geometry.half": False, "base.condition": "rough",
                           "effects": ["gravity", "plasticity"], "solver.petsc_options": {"ksp_type": "gmres"}}) == [
        "mesh.refine=0.5", "geometry.half=false", 'base.condition="rough"', 'effects=["gravity", "plasticity"]',
        'solver.petsc_options={ksp_type = "gmres"}']


def test_run_scene_takes_a_typed_scene(tmp_path):
    from model.runs.run import run_scene
    from model.scenes.typed import load_typed_scene
    typed = load_typed_scene("below-repose", ["mesh.refine=0.3", "loading.steps=1"])
    summary = run_scene(typed, tmp_path / "out")
    assert summary["converged"] is True and summary["parameters"]["mesh"]["refine"] == 0.3


def test_a_section_without_its_effect_says_how_to_add_it(tmp_path):
    """The refusal's own suggestion, pasted back, is accepted."""
    refused = sandpile("run", "below-repose", "--check", "--set", "construction.mode=layers", cwd=tmp_path)
    assert refused.returncode == 2
    line = one_error_line(refused)
    suggestion = line.split("e.g. --set '", 1)[1].split("'", 1)[0]
    assert suggestion == 'effects=["gravity","plasticity","construction"]'
    accepted = sandpile("run", "below-repose", "--check", "--set", "construction.mode=layers", "--set", suggestion,
                        cwd=tmp_path)
    assert accepted.returncode == 0, accepted.stderr


def test_an_experiment_whose_gravity_solve_stops_says_so(tmp_path):
    """The experiment is not made, the summary says why, and the folder is written."""
    out = tmp_path / "out"
    result = sandpile("run", "surface-probe", *with_sets("probe.x=0.3", "probe.y=0.3", "mesh.refine=0.5",
                                                        "solver.max_iterations=1", "solver.max_step_cuts=0"),
                      "--out", str(out), env_extra={"SANDPILE_CACHE_DIR": str(tmp_path / "cache")})
    assert result.returncode == 1
    one_error_line(result)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] is False
    assert summary["experiment"]["failure"] == "not made: the gravity solve did not converge"
    assert summary["experiment"]["held"] is None and summary["experiment"]["curve_force_displacement"] == []
