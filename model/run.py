"""Run a scene: mesh, solve, and write its outputs atomically.

Outputs in the run folder (default ``results/<scene>/``):

* ``summary.json``: resolved parameters, ``converged``, ``load_factor_reached``, the
  per-step Newton history, the time split, mesh sizes, plastic fraction, the global
  equilibrium check (base reaction against weight) and the software versions;
* ``fields.xdmf`` (+ ``.h5``) for ParaView: displacement (P1), cell-averaged stress
  (tension positive, [sxx, syy, szz, sxy]), plastic indicator (fraction of the cell's
  quadrature points at yield) and equivalent plastic strain;
* ``stress_qp.npz``: ``x`` (N,2), ``stress`` (N,4, tension positive), ``plastic`` (N,),
  ``weight`` (N,) = quadrature weight * |J|, for the whole pile (a half pile is
  mirrored: x -> -x, sxy -> -sxy);
* ``log.txt``: the convergence log.

Everything is first written to a hidden temporary folder beside the target and renamed
into place when complete, so a folder named ``results/<scene>`` is always whole. A run
whose solve fails still writes its last converged state, with ``converged: false``.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import shutil
import time
import uuid

import numpy as np
import ufl
from mpi4py import MPI

from meshes.pile import SEGMENT_TAG0, pile_msh_path

from . import fem_compat as fc
from . import states
from .pile_problem import problem_from_scene
from .scene import SceneError
from .solver import ElastoplasticSolver, ProbeLoad, SolveFailed, quadrature_degree_for

REPO_ROOT = pathlib.Path(__file__).resolve().parent.parent
#: step cuts of a failing probe increment: the force held is located to 1/2^3 of an increment
PROBE_STEP_CUTS = 3
#: Newton iterations per probe increment (a held increment takes about 10)
PROBE_ITERATIONS = 25


def default_out_dir(scene: dict) -> pathlib.Path:
    return REPO_ROOT / "results" / scene["name"]


def _json_ready(obj):
    """Refuse NaN/inf in outputs: they become None and are reported."""
    if isinstance(obj, dict):
        return {k: _json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_ready(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def mirror_half(data: dict) -> dict:
    """Whole-pile quadrature data from the half x >= 0: reflect x and the shear stress."""
    x_m = data["x"] * np.array([-1.0, 1.0])
    s_m = data["stress"] * np.array([1.0, 1.0, 1.0, -1.0])
    return {k: np.concatenate([v, {"x": x_m, "stress": s_m}.get(k, v)]) for k, v in data.items()}


def gather_quadrature_data(solver, half: bool) -> dict | None:
    """All quadrature-point data on rank 0 (None elsewhere), mirrored if half."""
    local = solver.quadrature_data()
    pieces = solver.comm.gather(local, root=0)
    if solver.comm.rank != 0:
        return None
    data = {k: np.concatenate([p[k] for p in pieces]) for k in local}
    # a deterministic order, independent of the partition: sort by position
    order = np.lexsort((data["x"][:, 1].round(12), data["x"][:, 0].round(12)))
    data = {k: v[order] for k, v in data.items()}
    return mirror_half(data) if half else data


def _cell_averages(solver):
    """Quadrature-weighted cell averages (owned cells) for the XDMF output."""
    n_owned = fc.num_owned_cells(solver.domain)
    w = solver.point_weights / solver.point_weights.sum()
    stress = np.einsum("q,cqk->ck", w, solver.stress_n[:n_owned])
    plastic = solver.plastic_n[:n_owned] @ w
    eps_p = solver.plastic_strain_eq[:n_owned] @ w
    return stress, plastic, eps_p


def write_fields(path: pathlib.Path, solver) -> None:
    stress, plastic, eps_p = _cell_averages(solver)
    functions = [
        fc.interpolate_to(solver.u, ("Lagrange", 1)),
        fc.dg0_function(solver.domain, stress, "stress", shape=(4,)),
        fc.dg0_function(solver.domain, plastic, "plastic"),
        fc.dg0_function(solver.domain, eps_p, "equivalent_plastic_strain"),
    ]
    fc.write_xdmf(path, solver.domain, functions, solver.comm)


def _wedge_check(scene: dict, data: dict, converged: bool):
    """The scaling-form checks of ``wedge_analysis`` on the final state (whole pile).

    The analytic wedge is the cohesionless theory with slope <= friction angle; for other
    scenes, or a solve that stopped, the entry says why it is absent."""
    from . import wedge_analysis, wedge_theory

    g, m = scene["geometry"], scene["material"]
    if not converged:
        return {"skipped": "the solve did not reach the full load"}
    if m["cohesion"] != 0:
        return {"skipped": "the analytic wedge is the cohesionless (c = 0) theory"}
    try:
        run = wedge_analysis.run_from_arrays(data["x"], data["stress"], data["plastic"], data["weight"],
                                             g["slope_deg"], m["friction_deg"], g["height"],
                                             scene["loading"]["unit_weight"], scene)
        return wedge_analysis.wedge_summary(run)
    except wedge_theory.SlopeTooSteepError as exc:
        return {"skipped": str(exc)}


def _finite_or_raise(name, array):
    if not np.all(np.isfinite(array)):
        raise FloatingPointError(f"non-finite values in {name}; refusing to write them")


def _say_to(lines, log, comm):
    def say(line):
        lines.append(line)
        if log is not None and comm.rank == 0:
            log(line)
    return say


def _experiment_load(problem, scene, domain, facet_tags):
    """The probe of a pile experiment as a solver ProbeLoad plus its monitor form.

    Basal segment: a uniform traction F d / w on the segment (width w), so the total force
    is F along d; monitor = mean of u . d over the segment. Body-force probe: a Gaussian
    body force F d g(x) / int g dx, g = exp(-|x - x0|^2 / (2 r^2)) (normalised on the
    domain, so the applied total is F even next to the surface); monitor = the g-weighted
    mean of u . d. FE frame, y up; the monitor is the displacement along the force."""
    if problem.basal_segment is not None:
        seg = problem.basal_segment
        tag = SEGMENT_TAG0 + seg["segment"]
        direction = seg["direction_vector"]
        lo, hi = seg["span"]
        amplitude = seg["force"] / (hi - lo)
        load = ProbeLoad(tractions=[((tag,), lambda x, n: ufl.as_vector([amplitude * direction[0],
                                                                          amplitude * direction[1]]))])
        ds = fc.measure_ds(domain, facet_tags, quadrature_degree=4)
        return load, {"kind": "basal_segment", "tag": tag, "direction": direction, "force": seg["force"],
                      "steps": seg["steps"], "span": (lo, hi),
                      "measure": lambda u: ufl.dot(u, ufl.as_vector(direction)) / (hi - lo) * ds(tag)}
    probe = problem.probe
    height = problem.height
    angle = math.radians(probe["direction_deg"])
    direction = (math.cos(angle), math.sin(angle))
    x0 = (probe["x"] * height, probe["y"] * height)
    radius = probe["radius"] * height
    x = ufl.SpatialCoordinate(domain)
    gauss = ufl.exp(-((x[0] - x0[0]) ** 2 + (x[1] - x0[1]) ** 2) / (2.0 * radius ** 2))
    # the solver's own rule, so that the force it assembles is the one normalised here
    dx = fc.measure_dx(domain, quadrature_degree_for(problem.degree))
    mass = fc.assemble_scalar(fc.compile_form(gauss * dx), domain.comm)
    if mass <= 1e-14 * radius ** 2:
        raise SceneError(f"probe at ({probe['x']}, {probe['y']}) H: its body force lies outside the pile")
    # probe.force is the whole pile's total: a half pile (symmetric probe) carries half of it
    amplitude = probe["force"] / (2.0 * mass if problem.mesh_spec.half else mass)
    load = ProbeLoad(body_force=lambda x: amplitude * ufl.exp(-((x[0] - x0[0]) ** 2 + (x[1] - x0[1]) ** 2)
                                                               / (2.0 * radius ** 2)) * ufl.as_vector(direction))
    return load, {"kind": "body_force_probe", "direction": direction, "force": probe["force"],
                  "steps": probe["steps"], "centre": x0, "radius": radius,
                  "measure": lambda u: gauss * ufl.dot(u, ufl.as_vector(direction)) / mass * dx}


def _experiment_phase(solver, experiment, say):
    """Ramp the probe factor 0 -> 1 in ``steps`` increments (force control), recording
    the force-displacement curve (force along d, mean displacement along d, measured from
    the gravity state). Stops at the first increment that cannot be held."""
    if experiment["kind"] == "basal_segment":
        reaction = solver.release_support("segment")
        experiment["gravity_reaction"] = [float(r) for r in reaction]
    # a probe increment that fails is the experiment's answer (the force cannot be held),
    # not a step to rescue: no viscoplastic continuation, a few step cuts to locate it
    solver.settings = dataclasses.replace(solver.settings, viscous_continuation="never",
                                          dilatancy_continuation="never",
                                          max_step_cuts=min(solver.settings.max_step_cuts, PROBE_STEP_CUTS),
                                          max_iterations=min(solver.settings.max_iterations, PROBE_ITERATIONS))
    monitor = fc.compile_form(experiment.pop("measure")(solver.u))
    u0 = fc.assemble_scalar(monitor, solver.comm)
    curve, held, failure = [[0.0, 0.0]], True, None
    steps = experiment["steps"]
    for k in range(1, steps + 1):
        try:
            solver.solve(1, target=k / steps, load="probe")
        except SolveFailed as exc:
            held, failure = False, exc
            say(f"experiment: the force cannot be held beyond {exc.load_factor_reached * experiment['force']:.4g} "
                f"({exc})")
            break
        curve.append([solver.reached_probe_factor * experiment["force"],
                      fc.assemble_scalar(monitor, solver.comm) - u0])
    if not held and solver.reached_probe_factor * experiment["force"] > curve[-1][0]:
        # the failing increment's step cuts converged part of the way: that state is kept
        curve.append([solver.reached_probe_factor * experiment["force"],
                      fc.assemble_scalar(monitor, solver.comm) - u0])
    forces, moves = np.array(curve).T
    secant = [float(f / m) if m != 0 else None for f, m in zip(forces[1:], moves[1:])]
    experiment.update({"curve_force_displacement": curve, "held": held,
                       "force_held": float(forces[-1]),
                       "failure": None if failure is None else str(failure),
                       "secant_stiffness": secant,
                       "plastic_fraction_after": float(solver._global_mean(solver.plastic_n))})
    experiment["direction"] = list(experiment["direction"])
    return experiment


def _pour_in_layers(solver, problem, construction, say):
    """Pour the pile as N similar piles of heights H k/N (apex on the axis, same slope):
    layer k is the material under the k-th pile and not under the (k-1)-th, placed
    unstressed on the deformed pile below it; its weight is ramped in
    ``steps_per_layer`` increments with the placed layers' weight held. The mesh
    conforms to the layers (``PileMeshSpec.layers``), so each layer's free surface is a
    straight chain of element edges at the slope. Returns the per-layer record (points
    placed, Newton iterations); a layer that fails raises ``SolveFailed`` naming the
    layer and its layer load factor (the weight factor of that layer, 0 to 1)."""
    spec = problem.mesh_spec
    n, steps = construction["layers"], construction["steps_per_layer"]
    x = solver.quadrature_points()
    slope = math.tan(math.radians(spec.slope_deg))
    solver.load_factor.value = 1.0          # gravity on the placed material: weight 1
    solver.reached_load_factor = 1.0
    layers = []
    for k in range(1, n + 1):
        height = spec.height * k / n
        # whole cells, by their centroid (the mean of their quadrature points)
        centre = x.mean(axis=1)
        under_cell = centre[:, 1] <= height - np.abs(centre[:, 0]) * slope if k < n else np.ones(len(x), dtype=bool)
        under = np.repeat(under_cell[:, None], x.shape[1], axis=1)
        before = len(solver.steps)
        placed = solver.start_layer(under)
        try:
            solver.solve(steps, target=1.0, load="probe")
        except SolveFailed as exc:
            raise SolveFailed(f"layer {k}/{n} (pile height {height / spec.height:.3f} H): {exc}",
                              exc.load_factor_reached, exc.residual_stalled_at) from None
        solver.finish_layer()
        iterations = sum(s.iterations for s in solver.steps[before:])
        say(f"layer {k}/{n}: pile height {height / spec.height:.3f} H, {placed} points placed, "
            f"{iterations} Newton iterations")
        layers.append({"layer": k, "height": height, "points_placed": placed, "newton_iterations": iterations})
    return {"mode": "layers", "layers": layers}


def _equilibrium(solver, half):
    """Vertical force balance of the final state: support reactions + every external
    force (gravity, probe, released reactions) = 0, relative to the weight."""
    # (a vertex shared by two supports, e.g. a segment's end, counts once)
    support_y = [dofs for comp, spec, dofs in solver.dirichlet_dofs if comp == 1]
    reaction = solver.base_reaction(np.unique(np.concatenate(support_y))) if support_y else 0.0
    external = solver.external_force_y()
    weight = solver.weight()
    factor = 2.0 if half else 1.0
    scale = abs(weight) if weight else max(abs(external), 1e-300)
    return {"weight": factor * weight, "base_reaction_y": factor * reaction,
            "external_force_y": factor * external,
            "relative_error": abs(reaction + external) / scale}


def run_scene(scene: dict, out_dir: pathlib.Path | None = None, log=None, progress: bool = False,
              comm=MPI.COMM_WORLD, state_dir=None) -> dict:
    """Mesh and solve a validated scene; write its outputs; return the summary.

    Only what the scene declares is built: no return map without ``plasticity`` (one
    linear solve), no gravity form without ``gravity``, a probe form only for an
    experiment, no XDMF / stress_qp / wedge analysis unless ``outputs`` asks. An
    experiment (probe or basal segment) starts from the stored gravity state
    (``model.states``), computing and storing it once when missing. The summary has
    ``converged`` False (and the last converged state is written) when a solve stopped."""
    if "domain" in scene:
        from .general_problem import run_general
        return run_general(scene, out_dir, log=log, comm=comm)
    t_start = time.perf_counter()
    out_dir = pathlib.Path(out_dir) if out_dir is not None else default_out_dir(scene)
    problem = problem_from_scene(scene)  # validates everything before meshing
    start_scene = states.resolve_start_from(scene)
    experiment_declared = problem.probe is not None or problem.basal_segment is not None
    use_state = experiment_declared or start_scene is not None
    lines = []
    say = _say_to(lines, log, comm)

    t_mesh = time.perf_counter()
    msh = pile_msh_path(problem.mesh_spec) if comm.rank == 0 else None
    msh = comm.bcast(msh, root=0)
    domain, _, facet_tags = fc.mesh_from_msh(msh, comm)
    t_mesh = time.perf_counter() - t_mesh

    probe_load, experiment = (_experiment_load(problem, scene, domain, facet_tags) if experiment_declared
                              else (None, None))
    layered = scene.get("construction", {}).get("mode") == "layers"
    construction = None
    if layered:   # the solver's second load factor ramps each new layer's weight
        problem = dataclasses.replace(problem, newton=dataclasses.replace(problem.newton,
                                                                          viscous_continuation="never"))
    solver = ElastoplasticSolver(domain, facet_tags, problem.material, list(problem.supports),
                                 unit_weight=problem.unit_weight, degree=problem.degree,
                                 settings=problem.newton, log=say, elastic_only=not problem.plastic,
                                 gravity=problem.gravity, probe=probe_load, construction=layered,
                                 filler_stiffness=scene["construction"]["filler_stiffness"] if layered else None)
    sizes = solver.mesh_sizes()
    say(f"scene {scene['name']}: {sizes['cells']} cells, {sizes['dofs']} dofs, "
        f"{sizes['quadrature_points']} quadrature points, P{problem.degree}, {comm.size} rank(s), "
        f"effects {', '.join(problem.effects)}")
    converged, failure, collapse = True, None, None
    gravity_state = {"source": "solved"}
    key = states.state_key(start_scene or scene) if use_state else None
    stored = states.load(key, comm, state_dir) if use_state else None
    if stored is not None:
        solver.load_state(stored)
        gravity_state = {"source": "stored", "key": key,
                         "from_scene": (start_scene or scene)["name"]}
        say(f"gravity: started from the stored converged state {key} (scene {gravity_state['from_scene']!r})")
    elif layered:
        try:
            construction = _pour_in_layers(solver, problem, scene["construction"], say)
        except SolveFailed as exc:
            converged, failure = False, exc
            say(f"STOPPED: {exc}")
    elif scene["loading"].get("mode", "steps") == "ramp-to-collapse":
        # gravity raised until equilibrium is lost: the collapse load factor, bracketed
        from . import limit_load
        solver.settings = limit_load.limit_load_settings(rtol=solver.settings.rtol, atol=solver.settings.atol,
                                                         linear_solver=solver.settings.linear_solver)
        wrapped = limit_load.LimitLoadProblem(solver, domain, None, facet_tags, pathlib.Path(msh), {}, {}, {},
                                              problem.unit_weight)
        result = limit_load.ramp_to_collapse(wrapped, "gravity", initial=scene["loading"].get("initial_factor", 1.0),
                                             rtol=scene["loading"].get("collapse_rtol", 1e-2), log=say)
        collapse = result.as_dict()
        converged = result.converged
        # the state kept is the last converged one, at the collapse load factor
    else:
        # linear elasticity is linear in the load: one solve; c = 0 plasticity: loading.steps
        steps = problem.steps if problem.plastic else 1
        try:
            solver.solve(steps, target=scene["loading"].get("target", 1.0), progress=progress)
        except SolveFailed as exc:
            converged, failure = False, exc
            say(f"STOPPED: {exc}")
        if use_state and converged:
            states.save(key, solver.state(), comm, state_dir)
            gravity_state = {"source": "solved and stored", "key": key}
    if converged and experiment is not None:
        experiment = _experiment_phase(solver, experiment, say)

    if experiment is not None and "measure" in experiment:   # gravity stopped: no experiment was made
        experiment.pop("measure")
        experiment.update({"held": None, "force_held": None, "curve_force_displacement": [],
                           "failure": "not made: the gravity solve did not converge"})
    equilibrium = _equilibrium(solver, problem.mesh_spec.half)
    plastic_mean = float(solver._global_mean(solver.plastic_n))   # collective: every rank
    outputs = scene["outputs"]
    want_wedge = outputs["wedge"] and problem.plastic and experiment is None
    data = gather_quadrature_data(solver, problem.mesh_spec.half) if (outputs["stress_qp"] or want_wedge) else None
    summary = None
    if comm.rank == 0:
        if data is not None:
            _finite_or_raise("stress", data["stress"])
            plastic_fraction = float(np.sum(data["weight"] * data["plastic"]) / np.sum(data["weight"]))
        else:
            plastic_fraction = plastic_mean
        summary = {
            "scene": scene["name"],
            "parameters": {k: v for k, v in scene.items() if k != "source"},
            "scene_file": scene.get("source"),
            "effects": list(problem.effects),
            "converged": converged,
            "load_factor_reached": float(solver.reached_load_factor),
            "first_yield_load_factor": solver.first_yield_load_factor,
            "collapse_load_factor": None if collapse is None else collapse["collapse_load_factor"],
            "collapse": collapse,
            "construction": construction,
            "failure": None if failure is None else {
                "message": str(failure), "load_factor_reached": failure.load_factor_reached,
                "residual_stalled_at": failure.residual_stalled_at},
            "gravity_state": gravity_state,
            "steps": [vars(s) for s in solver.steps],
            "newton_iterations_total": int(sum(s.iterations for s in solver.steps)),
            "timing_s": {**solver.timings.as_dict(), "meshing": t_mesh},
            "work": {**solver.counters.as_dict(), "residual_terms": solver.residual_terms,
                     "return_map": problem.plastic, "half_domain": problem.mesh_spec.half},
            "mesh": sizes,
            "plastic_fraction": plastic_fraction,
            "equilibrium": equilibrium,
            "versions": fc.versions(),
            "experiment": experiment,
            "wedge": (_wedge_check(scene, data, converged) if want_wedge else
                      {"skipped": "not requested (outputs.wedge = false), elastic, or an experiment after gravity"}),
        }
    arrays = None
    if comm.rank == 0 and outputs["stress_qp"]:
        arrays = {"stress_qp.npz": {k: data[k] for k in ("x", "stress", "plastic", "weight")}}
    return write_run_folder(out_dir, comm, summary, lines, t_start, solver if outputs["fields"] else None, arrays)


def write_run_folder(out_dir: pathlib.Path, comm, summary: dict, lines: list, t_start: float,
                     fields_of=None, arrays: dict | None = None) -> dict:
    """Write a run's folder atomically: everything goes to a hidden temporary folder
    beside ``out_dir`` (``fields.xdmf`` of the solver ``fields_of`` if given, on every
    rank; ``arrays`` {file name: {name: array}} as .npz, ``summary.json`` and ``log.txt``
    on rank 0), which is then renamed into place; on any error it is removed. Returns the
    summary (on every rank), with ``files`` and ``timing_s.run_total`` filled in."""
    out_dir = pathlib.Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = comm.bcast(out_dir.parent / f".{out_dir.name}.tmp-{uuid.uuid4().hex[:8]}" if comm.rank == 0 else None)
    if comm.rank == 0:
        tmp.mkdir()
    comm.barrier()
    error = None
    try:
        if fields_of is not None:
            write_fields(tmp / "fields.xdmf", fields_of)
        if comm.rank == 0:
            summary["timing_s"]["run_total"] = time.perf_counter() - t_start
            for name, content in (arrays or {}).items():
                np.savez(tmp / name, **content)
            summary["files"] = sorted([p.name for p in tmp.iterdir()] + ["log.txt", "summary.json"])
            (tmp / "summary.json").write_text(json.dumps(_json_ready(summary), indent=2, allow_nan=False))
            (tmp / "log.txt").write_text("\n".join(lines) + "\n")
            _replace_dir(tmp, out_dir)
    except BaseException as exc:   # noqa: BLE001 -- re-raised below, on every rank
        error = exc
    # every rank learns of a failure on any rank (no rank left waiting), then raises
    failed = comm.allreduce(error is not None, op=MPI.LOR)
    if failed:
        if comm.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
        if error is not None:
            raise error
        raise RuntimeError("writing the run folder failed on another rank")
    return comm.bcast(summary, root=0)


def _replace_dir(tmp: pathlib.Path, out_dir: pathlib.Path) -> None:
    """Move a finished temporary folder into place (the old one goes only after)."""
    old = None
    if out_dir.exists():
        old = out_dir.parent / f".{out_dir.name}.old-{uuid.uuid4().hex[:8]}"
        os.replace(out_dir, old)
    os.replace(tmp, out_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
