"""Command line: ``sandpile`` (the same as ``python -m model``).

``sandpile run SCENE [--set section.key=value ...] [--out DIR] [--check]``,
``sandpile keys [SECTION]`` (every scene key with type, default and meaning),
``sandpile scenes``, ``sandpile point ...`` (material-point driver), ``sandpile --version``.

Exit codes: 0 success; 1 a solve that stopped before the full load (its last converged
state and a summary with ``converged: false`` are written); 2 invalid input, refused
before any meshing or computation, with one line naming the problem and nothing written.
"""
from __future__ import annotations

import argparse
import json
import logging
import pathlib
import sys

# dolfinx's JIT logs every compilation at INFO on the root logger; keep the console for
# the convergence log (set before anything configures logging)
logging.basicConfig(level=logging.WARNING)
# setuptools (used by the JIT) lowers the root logger's level to INFO while it builds a
# form; the handler's own level keeps its lines off the console
for _handler in logging.getLogger().handlers:
    _handler.setLevel(logging.WARNING)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own exit code is 2 as well; keep it one line
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _version() -> str:
    from model.core.provenance import package_version
    return f"sandpile {package_version()}"


def _parser():
    p = _Parser(prog="sandpile", description="Mohr-Coulomb sandpile model (also: python -m model)")
    p.add_argument("--version", action="version", version=_version())
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    from model.scenes.schema import keys_help_text
    run = sub.add_parser("run", help="run a scene (a name in model/scenes or a TOML path)", epilog=keys_help_text(),
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    run.add_argument("scene")
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                     help="override a scene key (see `sandpile keys`); booleans: true or false")
    run.add_argument("--out", type=pathlib.Path, default=None,
                     help="output folder (default ./results/<scene>, ./results/<scene>+<overrides> with --set)")
    run.add_argument("--check", action="store_true", help="validate the scene and overrides; compute nothing")
    run.add_argument("--quiet", action="store_true", help="no per-step log and no progress bar")
    keys = sub.add_parser("keys", help="list every scene key with its type, default and meaning")
    keys.add_argument("section", nargs="?", default=None)
    keys.add_argument("--markdown", action="store_true", help="as the Markdown table of README's key reference")
    point = sub.add_parser("point", help="material-point driver: stresses along a strain path")
    for name in ("E", "nu", "c", "phi", "psi"):
        point.add_argument(f"--{name}", type=float, required=True)
    point.add_argument("--strain-path", type=pathlib.Path, required=True)
    sub.add_parser("scenes", help="list the scenes in model/scenes")
    return p


def _fail(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return 2


def _out_problem(out: pathlib.Path) -> str | None:
    """Why --out cannot take the run's results (it is replaced as a whole), or None."""
    for p in (out, *out.parents):
        if p.exists() and not p.is_dir():
            return f"--out {out}: {p} exists and is not a folder"
    if out.is_dir() and any(out.iterdir()) and not (out / "summary.json").is_file():
        return (f"--out {out}: an existing folder that is not the output of a run (no summary.json); "
                "refusing to replace it")
    return None


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "point":
        from model.constitutive.material import MaterialParameterError, MohrCoulomb
        from model.constitutive.material_point import StrainPathError, read_strain_path, run_strain_path, write_stress_csv
        try:
            material = MohrCoulomb(E=args.E, nu=args.nu, cohesion=args.c, friction_deg=args.phi,
                                   dilatancy_deg=args.psi)
            strains = read_strain_path(args.strain_path)
        except (MaterialParameterError, StrainPathError) as exc:
            return _fail(str(exc))
        write_stress_csv(run_strain_path(material, strains), sys.stdout)
        return 0
    from model.scenes.load import available_scenes, load_scene
    from model.scenes.schema import SceneError, key_reference_text
    if args.command == "scenes":
        print("\n".join(available_scenes()))
        return 0
    if args.command == "keys":
        try:
            print(key_reference_text(args.section, markdown=args.markdown))
        except SceneError as exc:
            return _fail(str(exc))
        return 0
    from meshes.pile import MeshParameterError

    from model.constitutive.material import MaterialParameterError
    try:
        scene = load_scene(args.scene, args.overrides)
        if "domain" in scene:
            from model.runs.general_problem import check_general
            check_general(scene)  # the file's groups against the boundary table
        else:
            from model.runs.pile_problem import problem_from_scene
            from model.runs.states import resolve_start_from
            problem_from_scene(scene)  # every check that does not need a mesh
            resolve_start_from(scene)
    except SceneError as exc:
        return _fail(str(exc))
    except MeshParameterError as exc:  # PileMeshSpec validates in its constructor (cell-count cap)
        return _fail(f"mesh: {exc}")
    except MaterialParameterError as exc:
        return _fail(f"material: {exc}")
    from model.runs.run import default_out_dir, run_scene
    out = args.out or default_out_dir(scene, args.overrides)
    problem = _out_problem(out)
    if problem:
        return _fail(problem)
    if args.check:
        print(f"ok: scene {scene['name']!r} ({scene['source']}) is valid"
              + (f" with {len(args.overrides)} override(s)" if args.overrides else "")
              + f"; a run would write {out}")
        return 0
    log = None if args.quiet else (lambda line: print(line, flush=True))
    # on a terminal: a progress bar, the log lines written around it; otherwise the log's
    # one line per step
    summary = run_scene(scene, out, log=log, progress=not args.quiet and sys.stderr.isatty(),
                        overrides=args.overrides)
    from mpi4py import MPI
    if MPI.COMM_WORLD.rank == 0:
        brief = {k: summary[k] for k in ("scene", "converged", "load_factor_reached", "plastic_area_fraction",
                                         "newton_iterations_total")}
        brief["time_s"] = round(summary["timing_s"]["run_total"], 2)
        brief["cells"] = summary["mesh"]["cells"]
        if "equilibrium" in summary:
            brief["equilibrium_relative_error"] = summary["equilibrium"]["relative_error"]
        if summary.get("collapse_load_factor") is not None:
            brief["collapse_load_factor"] = summary["collapse_load_factor"]
        if summary.get("experiment"):
            brief["experiment_held"] = summary["experiment"]["held"]
            brief["experiment_force_held"] = summary["experiment"]["force_held"]
        print(json.dumps(brief))
        print(f"outputs in {out}")
        if not summary["converged"]:
            print(f"error: {summary['failure']['message']}", file=sys.stderr)
    return 0 if summary["converged"] else 1


def console() -> None:
    """The ``sandpile`` console command (pyproject ``[project.scripts]``)."""
    sys.exit(main())
