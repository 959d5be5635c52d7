"""Scenes: TOML files that say what to simulate, validated once, up front.

A scene is data. ``load_scene(name_or_path, overrides)`` reads the TOML file (a name
resolves to ``model/scenes/<name>.toml``), fills defaults, applies ``--set
section.key=value`` overrides, and validates every key and value before anything is
meshed or computed. Any problem raises ``SceneError`` with one line naming the key.

Keys and meanings (units: lengths in pile heights H unless stated, stresses in rho g H):

=========================  ===================================================================
geometry.slope_deg         angle of the flanks from the horizontal (degrees)
geometry.height            pile height H (length unit of the problem)
geometry.half              compute the half pile x >= 0 with a symmetry condition on the axis
mesh.size                  target element size far from the refinements, relative to H
mesh.apex_size             element size at the apex, relative to H (grading; default = size)
mesh.surface_size          element size on the free surface, relative to H (default = size)
mesh.grading_length        distance over which sizes grow back to mesh.size, relative to H
material.E                 Young's modulus (units of rho g H)
material.nu                Poisson's ratio
material.cohesion          cohesion c >= 0 (units of rho g H)
material.friction_deg      friction angle phi (degrees)
material.dilatancy_deg     dilatancy angle psi, 0 <= psi <= phi (psi = phi: associated flow)
loading.steps              number of equal gravity increments from 0 to rho g
loading.unit_weight        rho g (default 1)
solver.degree              displacement degree, 1 or 2
solver.rtol / atol         Newton: ||R|| <= atol + rtol ||F_ext||
solver.max_iterations      Newton iterations per load step
solver.max_step_cuts       step halvings allowed before the solve stops
solver.linear_solver       mumps | petsc-lu | gmres-gamg
solver.*_continuation      viscous_ / dilatancy_continuation: on-failure | always | never, the
                           Duvaut-Lions and the psi-from-phi-down continuations of a failing step
solver.stall_iterations    abandon a Newton attempt whose residual has not halved in this many
                           iterations (psi < phi first attempts, continuation stages; 0: never)
base.condition             rough (u = 0 on the base) | frictionless (u_y = 0 on the base)
base.segments              split the base into this many tagged segments (0: one base)
outputs.fields             write XDMF fields for ParaView
outputs.stress_qp          write stress_qp.npz (stresses at every quadrature point)
outputs.wedge              run the scaling-form wedge checks on the final state (piles, c = 0)
=========================  ===================================================================

Effects (top-level ``effects = [...]``, default ``["gravity", "plasticity"]``): what the
scene simulates; the runner builds only the forms, state and outputs they imply.

=====================  ==========================================================================
gravity                the body force (0, -rho g), ramped by the main load factor
plasticity             the Mohr-Coulomb return map; without it the body is linear elastic
                       (no return map is ever called, and the gravity load is one linear solve)
body_force_probe       a localized body force added after gravity ([probe] section)
basal_segment_load     a force on one base segment, force controlled, after gravity
                       ([basal_segment] section; needs base.segments >= 1)
construction           how gravity is applied ([construction]: mode = "switch-on")
=====================  ==========================================================================

Optional sections (allowed only with their effect or mode):

=========================  ===================================================================
probe.x, probe.y           centre of the probe (FE frame, units of H; axis x = 0, base y = 0)
probe.radius               Gaussian radius of the probe's body force (units of H)
probe.force                total probe force (units of rho g H^2 per unit thickness)
probe.direction_deg        direction of the force, from +x counterclockwise (90: upward)
probe.steps                probe increments
basal_segment.segment      which segment (0-based, increasing x) carries the force
basal_segment.force        total force on the segment (units of rho g H^2 per unit thickness)
basal_segment.direction    "vertical" (upward) or "yield" (along the analytic wedge's near-vertical
                           slip direction at the slope, below repose; see wedge_theory)
basal_segment.steps        force increments
start_from.scene           start from the stored converged gravity state of this scene
start_from.set             its overrides (list of "section.key=value")
construction.mode          "switch-on" (all gravity at once, in loading.steps increments) or
                           "layers": the pile poured as similar piles of heights H k/N
                           (k = 1..N, N = construction.layers), each new layer placed unstressed
                           and its weight ramped in construction.steps_per_layer increments;
                           material not yet placed is a soft elastic filler of stiffness
                           construction.filler_stiffness x C (default 1e-4); without
                           plasticity in effects the pour is linear elastic
construction.conforming_mesh  true (default): the mesh conforms to the layers (each layer's free
                           surface a chain of element edges at the slope); false: the scene's
                           plain mesh, layers made of the whole cells whose centroid is under
                           the k-th pile (staircase surfaces)
domain.msh                 a gmsh .msh file with physical groups (instead of a pile)
boundaries.<group>         fixed | roller_x | roller_y | free | traction:<load name>
loads.<name>.pressure      normal pressure on the groups naming the load (compression > 0)
loads.<name>.traction      [tx, ty] traction (FE frame)
loading.mode               "steps" (ramp to loading.target) or "ramp-to-collapse"
loading.collapse_load      what ramp-to-collapse raises: "gravity" or a load name
loading.collapse_rtol      relative width of the collapse bracket
=========================  ===================================================================

A pile is computed on the half domain x >= 0 whenever geometry, loads and supports are
symmetric: ``geometry.half`` defaults to true, becomes false by itself for an asymmetric
probe or basal segment, and ``half = true`` with an asymmetric load is refused.
"""
from __future__ import annotations

import copy
import math
import pathlib
import tomllib

SCENE_DIR = pathlib.Path(__file__).parent / "scenes"


class SceneError(ValueError):
    """A scene file or an override is invalid; the message names the key."""


def _finite(x):
    return math.isfinite(x)


# (type, check, requirement text); None check = any value of the type
CONTINUATION_MODES = ("on-failure", "always", "never")
SCHEMA: dict[str, dict[str, tuple]] = {
    "geometry": {
        "slope_deg": (float, lambda x: 0 < x < 90, "an angle in (0, 90) degrees"),
        # bounded: the mesh-size estimate squares lengths (1e300 overflowed, 1e-300 divided by 0)
        "height": (float, lambda x: 1e-3 <= x <= 1e3, "a length in [1e-3, 1e3]"),
        "half": (bool, None, "true or false"),
    },
    "mesh": {
        "size": (float, lambda x: 0 < x <= 1, "in (0, 1] (relative to the height)"),
        "apex_size": (float, lambda x: 0 < x <= 1, "in (0, 1] (relative to the height)"),
        "surface_size": (float, lambda x: 0 < x <= 1, "in (0, 1] (relative to the height)"),
        "grading_length": (float, lambda x: 0 < x <= 10, "in (0, 10] (relative to the height)"),
    },
    "material": {
        "E": (float, lambda x: x > 0 and _finite(x), "positive and finite"),
        "nu": (float, lambda x: -1 < x < 0.5, "in (-1, 0.5)"),
        "cohesion": (float, lambda x: x >= 0 and _finite(x), ">= 0 and finite"),
        "friction_deg": (float, lambda x: 0 < x < 90, "an angle in (0, 90) degrees"),
        "dilatancy_deg": (float, lambda x: 0 <= x < 90, "an angle in [0, friction_deg] degrees"),
    },
    "loading": {
        "steps": (int, lambda x: 1 <= x <= 100000, "an integer in [1, 100000]"),
        "unit_weight": (float, lambda x: x > 0 and _finite(x), "positive and finite"),
    },
    "solver": {
        "degree": (int, lambda x: x in (1, 2), "1 or 2"),
        "rtol": (float, lambda x: 0 < x < 1, "in (0, 1)"),
        "atol": (float, lambda x: x >= 0 and _finite(x), ">= 0"),
        "max_iterations": (int, lambda x: 1 <= x <= 1000, "an integer in [1, 1000]"),
        "max_step_cuts": (int, lambda x: 0 <= x <= 30, "an integer in [0, 30]"),
        "linear_solver": (str, lambda x: x in ("mumps", "petsc-lu", "gmres-gamg"), "mumps, petsc-lu or gmres-gamg"),
        "viscous_continuation": (str, lambda x: x in CONTINUATION_MODES, "on-failure, always or never"),
        "dilatancy_continuation": (str, lambda x: x in CONTINUATION_MODES, "on-failure, always or never"),
        "stall_iterations": (int, lambda x: 0 <= x <= 1000, "an integer in [0, 1000]"),
    },
    "base": {
        "condition": (str, lambda x: x in ("rough", "frictionless"), "rough or frictionless"),
        "segments": (int, lambda x: 0 <= x <= 1000, "an integer in [0, 1000]"),
    },
    "outputs": {
        "fields": (bool, None, "true or false"),
        "stress_qp": (bool, None, "true or false"),
        "wedge": (bool, None, "true or false"),
    },
    # optional sections: present only when declared (with their effect)
    "probe": {
        "x": (float, lambda x: -10 <= x <= 10, "a coordinate in [-10, 10] (units of H)"),
        "y": (float, lambda x: 0 <= x <= 10, "a height in [0, 10] (units of H)"),
        "radius": (float, lambda x: 1e-4 <= x <= 1, "in [1e-4, 1] (units of H)"),
        "force": (float, lambda x: _finite(x) and x != 0, "a finite, non-zero force"),
        "direction_deg": (float, lambda x: -360 <= x <= 360, "an angle in [-360, 360] degrees"),
        "steps": (int, lambda x: 1 <= x <= 1000, "an integer in [1, 1000]"),
    },
    "basal_segment": {
        "segment": (int, lambda x: 0 <= x <= 1000, "an integer >= 0 (segment index)"),
        "force": (float, lambda x: _finite(x) and x > 0, "a positive finite force"),
        "direction": (str, lambda x: x in ("vertical", "yield"), "vertical or yield"),
        "steps": (int, lambda x: 1 <= x <= 1000, "an integer in [1, 1000]"),
    },
    "start_from": {
        "scene": (str, lambda x: len(x) > 0, "a scene name or path"),
        "set": (list, lambda x: all(isinstance(i, str) for i in x), "a list of \"section.key=value\" strings"),
    },
    "construction": {
        "mode": (str, lambda x: x in ("switch-on", "layers"), "switch-on or layers"),
        "layers": (int, lambda x: 1 <= x <= 50, "an integer in [1, 50]"),
        "steps_per_layer": (int, lambda x: 1 <= x <= 100, "an integer in [1, 100]"),
        "filler_stiffness": (float, lambda x: 1e-8 <= x <= 1e-1, "in [1e-8, 0.1] (relative to E)"),
        "conforming_mesh": (bool, None, "true or false"),
    },
    "domain": {
        "msh": (str, lambda x: x.endswith(".msh"), "a path to a gmsh .msh file"),
    },
}

EFFECTS = ("gravity", "plasticity", "body_force_probe", "basal_segment_load", "construction")
DEFAULT_EFFECTS = ["gravity", "plasticity"]
#: optional section -> the effect it belongs to
SECTION_EFFECT = {"probe": "body_force_probe", "basal_segment": "basal_segment_load",
                  "construction": "construction"}
PROBE_DEFAULTS = {"radius": 0.02, "direction_deg": 90.0, "steps": 4}
BASAL_DEFAULTS = {"direction": "vertical", "steps": 8}
LOADING_MODES = ("steps", "ramp-to-collapse")
BOUNDARY_CONDITIONS = ("fixed", "roller_x", "roller_y", "free")

DEFAULTS = {
    "geometry": {"slope_deg": 20.0, "height": 1.0, "half": True},
    "mesh": {"size": 0.05, "grading_length": 0.3},
    "material": {"E": 1000.0, "nu": 0.3, "cohesion": 0.0, "friction_deg": 30.0, "dilatancy_deg": 30.0},
    "loading": {"steps": 5, "unit_weight": 1.0},
    "solver": {"degree": 2, "rtol": 1e-10, "atol": 1e-13, "max_iterations": 40, "max_step_cuts": 6,
               "linear_solver": "mumps", "viscous_continuation": "on-failure",
               "dilatancy_continuation": "on-failure", "stall_iterations": 10},
    "base": {"condition": "rough", "segments": 0},
    "outputs": {"fields": True, "stress_qp": True, "wedge": True},
}

# loading keys beyond the table (mode and collapse search), checked in _loading_checks
LOADING_EXTRA = {
    "mode": (str, lambda x: x in LOADING_MODES, "steps or ramp-to-collapse"),
    "collapse_load": (str, lambda x: len(x) > 0, "gravity or a load name"),
    "collapse_rtol": (float, lambda x: 1e-4 <= x < 0.5, "in [1e-4, 0.5)"),
    "initial_factor": (float, lambda x: x > 0 and _finite(x), "positive and finite"),
    "target": (float, lambda x: x > 0 and _finite(x), "positive and finite"),
}
SCHEMA["loading"].update(LOADING_EXTRA)
OPTIONAL_SECTIONS = ("probe", "basal_segment", "start_from", "construction", "domain")

TOP_LEVEL = {"name": str, "description": str}
FREE_SECTIONS = ("effects", "boundaries", "loads")  # checked by their own functions
TOP_LEVEL_OVERRIDES = ("effects", "name", "description")  # --set effects=[...] works too


def scene_path(name_or_path: str) -> pathlib.Path:
    """A scene name (``at-repose``) or a path to a TOML file."""
    candidate = pathlib.Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists() or "/" in name_or_path:
        if not candidate.is_file():
            raise SceneError(f"scene file not found: {name_or_path}")
        return candidate
    path = SCENE_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in SCENE_DIR.glob("*.toml")))
        raise SceneError(f"unknown scene {name_or_path!r} (known: {known})")
    return path


def available_scenes() -> list[str]:
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def _coerce(key: str, value, kind):
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        try:
            value = float(value)
        except OverflowError:
            raise SceneError(f"{key}: an integer of {len(str(abs(value)))} digits is out of range; "
                             "must be a finite number") from None
    if kind is float and isinstance(value, float):
        if not math.isfinite(value):
            raise SceneError(f"{key} = {value!r}: must be a finite number")
        return value
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise SceneError(f"{key} = {value!r}: wrong type {type(value).__name__}, expected {kind.__name__}")
    return value


def parse_override(text: str) -> tuple[str, str, object]:
    """``section.key=value`` -> (section, key, value); the value is read as a TOML value,
    and as a bare string when it is not one (``base.condition=rough``). The top-level keys
    ``effects``, ``name`` and ``description`` give (None, key, value)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected section.key=value")
    dotted, raw = text.split("=", 1)
    dotted = dotted.strip()
    if dotted in TOP_LEVEL_OVERRIDES:   # effects=["gravity", "plasticity"], name=...
        try:
            value = tomllib.loads(f"v = {raw.strip()}")["v"]
        except ValueError:
            value = raw.strip()
        return None, dotted, value
    if dotted.count(".") != 1:
        raise SceneError(f"--set {text!r}: the key must be section.key, e.g. geometry.slope_deg")
    section, key = dotted.split(".")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except ValueError:  # TOMLDecodeError, or an integer beyond Python's digit limit
        value = raw.strip()
    return section, key, value


def _effects(value) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(e, str) for e in value):
        raise SceneError(f"effects = {value!r}: must be a list of effect names ({', '.join(EFFECTS)})")
    for effect in value:
        if effect not in EFFECTS:
            raise SceneError(f"effects: unknown effect {effect!r} (known: {', '.join(EFFECTS)})")
    if len(set(value)) != len(value):
        raise SceneError(f"effects = {value!r}: an effect is listed twice")
    return [e for e in EFFECTS if e in value]  # canonical order: equal scenes, equal keys


def _boundaries(value) -> dict:
    if not isinstance(value, dict):
        raise SceneError("boundaries must be a table [boundaries] of group = condition")
    out = {}
    for group, condition in value.items():
        key = f"boundaries.{group}"
        if not isinstance(condition, str):
            raise SceneError(f"{key} = {condition!r}: wrong type {type(condition).__name__}, expected str")
        if condition not in BOUNDARY_CONDITIONS and not (condition.startswith("traction:") and len(condition) > 9):
            raise SceneError(f"{key} = {condition!r}: must be one of {', '.join(BOUNDARY_CONDITIONS)} "
                             "or traction:<load name>")
        out[group] = condition
    return out


def _loads(value) -> dict:
    if not isinstance(value, dict):
        raise SceneError("loads must be tables [loads.<name>] with pressure = p or traction = [tx, ty]")
    out = {}
    for name, load in value.items():
        key = f"loads.{name}"
        if not isinstance(load, dict) or len(load) != 1 or next(iter(load)) not in ("pressure", "traction"):
            raise SceneError(f"{key}: must hold exactly one of pressure = p or traction = [tx, ty]")
        kind, amount = next(iter(load.items()))
        if kind == "pressure":
            amount = _coerce(f"{key}.pressure", amount, float)
        else:
            if (not isinstance(amount, list) or len(amount) != 2
                    or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in amount)):
                raise SceneError(f"{key}.traction = {amount!r}: must be a list of two numbers [tx, ty]")
            amount = [_coerce(f"{key}.traction", float(a), float) for a in amount]
        out[name] = {kind: amount}
    return out


def validate(data: dict) -> dict:
    """Check every section, key, type and range; return the scene with defaults filled."""
    scene = copy.deepcopy(DEFAULTS)
    scene["effects"] = list(DEFAULT_EFFECTS)
    explicit = {top: set(value) for top, value in data.items() if isinstance(value, dict)}
    for top, value in data.items():
        if top == "effects":
            scene["effects"] = _effects(value)
            continue
        if top == "boundaries":
            scene["boundaries"] = _boundaries(value)
            continue
        if top == "loads":
            scene["loads"] = _loads(value)
            continue
        if top in TOP_LEVEL:
            scene[top] = _coerce(top, value, TOP_LEVEL[top])
            name = scene[top]
            # the name becomes the folder results/<name>: "" or ".." would replace results/ itself
            if top == "name" and (name in ("", ".", "..") or not name.isprintable()
                                  or any(c in name for c in "/\\")):
                raise SceneError(f"name = {name!r}: must be a plain folder name (no path separators, "
                                 "not empty, '.' or '..')")
            continue
        if top not in SCHEMA:
            raise SceneError(f"unknown section or key {top!r} (known sections: {', '.join(SCHEMA)})")
        if not isinstance(value, dict):
            raise SceneError(f"{top} must be a table [{top}]")
        if top in OPTIONAL_SECTIONS:
            scene[top] = copy.deepcopy({"probe": PROBE_DEFAULTS, "basal_segment": BASAL_DEFAULTS}.get(top, {}))
        for key, item in value.items():
            full = f"{top}.{key}"
            if key not in SCHEMA[top]:
                raise SceneError(f"unknown key {full!r} (known in [{top}]: {', '.join(SCHEMA[top])})")
            kind, check, requirement = SCHEMA[top][key]
            item = _coerce(full, item, kind)
            if check is not None and not check(item):
                raise SceneError(f"{full} = {item!r}: must be {requirement}")
            scene[top][key] = item
    _cross_checks(scene)
    _effect_checks(scene, explicit)
    return scene


def probe_is_symmetric(probe: dict) -> bool:
    """A probe on the axis pushing along it is mirror symmetric."""
    return probe["x"] == 0.0 and math.isclose(math.sin(math.radians(probe["direction_deg"])) ** 2, 1.0)


def _effect_checks(scene: dict, explicit: dict) -> None:
    """Effects, their sections, the domain kind, loading mode and the half domain."""
    effects = scene["effects"]
    for section, effect in SECTION_EFFECT.items():
        if section in scene and effect not in effects:
            raise SceneError(f"[{section}] is given but effects does not list {effect!r}")
        if effect in effects and section not in scene and section != "construction":
            raise SceneError(f"effects lists {effect!r}: the scene needs a [{section}] section")
    for section, required in (("probe", ("x", "y", "force")), ("basal_segment", ("segment", "force"))):
        for key in required:
            if section in scene and key not in scene[section]:
                raise SceneError(f"{section}.{key} is required")
    if scene.get("construction", {}).get("mode") == "layers":
        if {"body_force_probe", "basal_segment_load"} & set(effects):
            raise SceneError("construction.mode = 'layers' cannot be combined with a probe or a basal segment yet "
                             "(both use the solver's second load factor)")
        if "domain" in scene:
            raise SceneError("construction.mode = 'layers' pours a pile; not available with domain.msh")
        scene["construction"].setdefault("layers", 5)
        scene["construction"].setdefault("steps_per_layer", 2)
        scene["construction"].setdefault("filler_stiffness", 1e-4)
        scene["construction"].setdefault("conforming_mesh", True)
    elif "construction" in scene:
        for key in ("layers", "steps_per_layer", "filler_stiffness", "conforming_mesh"):
            if key in scene["construction"]:
                raise SceneError(f"construction.{key} is used only with construction.mode = 'layers'")
    if "start_from" in scene and "scene" not in scene["start_from"]:
        raise SceneError("start_from.scene is required")
    loads = scene.get("loads", {})
    general = "domain" in scene
    if general:
        if "msh" not in scene["domain"]:
            raise SceneError("domain.msh is required")
        for section in ("geometry", "mesh", "base"):
            # (a resolved scene carries the defaults: validating it again must pass)
            if explicit.get(section) and scene[section] != DEFAULTS[section]:
                raise SceneError(f"[{section}] describes a pile; with domain.msh the geometry comes from the file "
                                 "(remove the section)")
        for effect in ("basal_segment_load", "body_force_probe"):
            if effect in effects:
                raise SceneError(f"effects: {effect!r} is a pile experiment; not available with domain.msh")
        if "start_from" in scene:
            raise SceneError("start_from works with piles only (domain.msh given)")
        if "boundaries" not in scene:
            raise SceneError("domain.msh needs a [boundaries] table mapping groups to conditions")
        named = {c.split(":", 1)[1] for c in scene["boundaries"].values() if c.startswith("traction:")}
        missing = sorted(named - set(loads))
        if missing:
            raise SceneError(f"boundaries: traction {missing[0]!r} has no [loads.{missing[0]}] table")
        unused = sorted(set(loads) - named)
        if unused:
            raise SceneError(f"loads.{unused[0]} is applied to no boundary group")
    else:
        for section in ("boundaries", "loads"):
            if section in scene:
                raise SceneError(f"[{section}] needs domain.msh (a pile has its own supports)")
    if "gravity" not in effects and not loads and not ({"body_force_probe", "basal_segment_load"} & set(effects)):
        raise SceneError("effects: without gravity there is no load (add gravity, a probe or loads)")
    if "gravity" not in effects and ({"body_force_probe", "basal_segment_load"} & set(effects)):
        raise SceneError("effects: the probe and basal-segment experiments load a pile under gravity; add gravity")
    loading = scene["loading"]
    mode = loading.get("mode", "steps")
    if mode == "ramp-to-collapse":
        if "plasticity" not in effects:
            raise SceneError("loading.mode = 'ramp-to-collapse' needs the plasticity effect (an elastic body "
                             "has no collapse load)")
        target = loading.get("collapse_load", "gravity")
        if target != "gravity" and target not in loads:
            raise SceneError(f"loading.collapse_load = {target!r}: not 'gravity' nor a load of [loads]")
        if target == "gravity" and "gravity" not in effects:
            raise SceneError("loading.collapse_load = 'gravity' but effects does not list gravity")
        if {"body_force_probe", "basal_segment_load"} & set(effects) or "start_from" in scene:
            raise SceneError("loading.mode = 'ramp-to-collapse' ramps the main load; it cannot be combined with "
                             "a probe, a basal segment or start_from")
    else:
        for key in ("collapse_load", "collapse_rtol", "initial_factor"):
            if key in loading:
                raise SceneError(f"loading.{key} is used only with loading.mode = 'ramp-to-collapse'")
    if "basal_segment" in scene:
        n = scene["base"]["segments"]
        if n < 1:
            raise SceneError("basal_segment_load needs base.segments >= 1 (the base split into segments)")
        seg = scene["basal_segment"]["segment"]
        if seg >= n:
            raise SceneError(f"basal_segment.segment = {seg}: the base has {n} segments (0..{n - 1})")
        if scene["basal_segment"]["direction"] == "yield" and scene["material"]["cohesion"] != 0:
            raise SceneError("basal_segment.direction = 'yield' uses the cohesionless wedge theory (c = 0)")
    if not general:
        asymmetric = []
        if "probe" in scene and not probe_is_symmetric(scene["probe"]):
            asymmetric.append("the probe is off the axis or not along it")
        if "basal_segment" in scene:
            asymmetric.append("a single base segment is loaded")
        if asymmetric:
            if "half" in explicit.get("geometry", ()) and scene["geometry"]["half"]:
                raise SceneError(f"geometry.half = true, but {asymmetric[0]}: the half pile would mirror the load "
                                 "(set geometry.half = false, or leave it out)")
            scene["geometry"]["half"] = False


def _cross_checks(scene: dict) -> None:
    material, geometry, mesh = scene["material"], scene["geometry"], scene["mesh"]
    if material["dilatancy_deg"] > material["friction_deg"]:
        raise SceneError(f"material.dilatancy_deg = {material['dilatancy_deg']!r}: must not exceed "
                         f"material.friction_deg = {material['friction_deg']!r}")
    if "domain" not in scene and material["cohesion"] == 0 and geometry["slope_deg"] > material["friction_deg"] + 1e-12:
        raise SceneError(
            f"geometry.slope_deg = {geometry['slope_deg']!r} exceeds material.friction_deg = "
            f"{material['friction_deg']!r} with material.cohesion = 0: a cohesionless slope steeper than its "
            "friction angle has no static solution (its surface layer cannot satisfy Mohr-Coulomb)")
    # the absurd size first: with a tiny mesh.size the message must name mesh.size, not apex_size
    if mesh["size"] < 2e-3:
        raise SceneError(f"mesh.size = {mesh['size']!r}: absurdly small for a 2D pile on this machine "
                         "(refused below 2e-3)")
    for key in ("apex_size", "surface_size"):
        if key in mesh and mesh[key] < 1e-4:
            raise SceneError(f"mesh.{key} = {mesh[key]!r}: absurdly small for a 2D pile on this machine "
                             "(graded sizes refused below 1e-4)")
        if key in mesh and mesh[key] > mesh["size"]:
            raise SceneError(f"mesh.{key} = {mesh[key]!r}: must not exceed mesh.size = {mesh['size']!r}")


def load_scene(name_or_path: str, overrides: list[str] | tuple = ()) -> dict:
    """Read, merge overrides into, and validate a scene. Raises SceneError."""
    path = scene_path(name_or_path)
    try:
        source = path.read_text()
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read the scene file ({exc.strerror or exc})") from None
    try:
        data = tomllib.loads(source)
    except ValueError as exc:  # TOMLDecodeError, or an integer beyond Python's digit limit
        raise SceneError(f"{path}: malformed TOML ({exc})") from None
    data.setdefault("name", path.stem)
    for text in overrides:
        section, key, value = parse_override(text)
        if section is None:
            data[key] = value
            continue
        if section not in SCHEMA:
            raise SceneError(f"--set {text!r}: unknown section {section!r} (known: {', '.join(SCHEMA)})")
        if key not in SCHEMA[section]:
            raise SceneError(f"--set {text!r}: unknown key {section + '.' + key!r}")
        kind = SCHEMA[section][key][0]
        if kind is str and not isinstance(value, str):
            value = str(value)
        data.setdefault(section, {})[key] = value
    scene = validate(data)
    scene["source"] = str(path)
    return scene
