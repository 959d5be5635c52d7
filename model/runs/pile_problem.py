"""From a validated scene to the pieces of a pile problem: mesh spec, material, supports.

Frame (FE, tension positive): x horizontal with the pile axis at x = 0, y vertical up,
base on y = 0, apex at (0, H). Gravity acts along -y with unit weight rho g.

Supports:

* rough base (default): u = 0 on the base (no slip, no lift);
* frictionless base: u_y = 0 on the base; the horizontal rigid mode is removed by the
  symmetry condition u_x = 0 on the axis (half pile) or at the apex (full pile, where
  symmetry makes u_x(apex) = 0 anyway);
* half pile: u_x = 0 on the axis x = 0 (mirror symmetry).
"""
from __future__ import annotations

import dataclasses

import math

from meshes.pile import AXIS, SEGMENT_TAG0, MeshParameterError, PileMeshSpec, base_tags

from model.constitutive.material import MaterialParameterError, MohrCoulomb
from model.scenes.schema import SceneError, mesh_sizes
from model.fem.solver import DirichletSpec, NewtonSettings


@dataclasses.dataclass(frozen=True)
class PileProblem:
    """Everything a pile run needs, checked before meshing. ``effects`` are the scene's;
    ``probe`` / ``basal_segment`` the resolved experiment loads (or None)."""
    mesh_spec: PileMeshSpec
    material: MohrCoulomb
    supports: tuple
    newton: NewtonSettings
    degree: int
    steps: int
    unit_weight: float
    effects: tuple = ("gravity", "plasticity")
    probe: dict | None = None
    basal_segment: dict | None = None

    @property
    def plastic(self) -> bool:
        return "plasticity" in self.effects

    @property
    def gravity(self) -> bool:
        return "gravity" in self.effects

    @property
    def height(self) -> float:
        return self.mesh_spec.height


def _conforming_layers(scene: dict) -> int:
    """Layers the mesh conforms to: construction.layers for a layered pour with
    construction.conforming_mesh (each layer's free surface then is a chain of element
    edges at the slope), else 0 (also for one layer: the plain pile)."""
    construction = scene.get("construction", {})
    layered = construction.get("mode") == "layers" and construction.get("conforming_mesh", True)
    layers = int(construction["layers"]) if layered else 0
    return layers if layers > 1 else 0


def mesh_spec_from_scene(scene: dict) -> PileMeshSpec:
    g, b = scene["geometry"], scene["base"]
    m = mesh_sizes(scene)   # the scene's sizes divided by mesh.refine
    spec = PileMeshSpec(slope_deg=g["slope_deg"], height=g["height"], size=m["size"], half=g["half"],
                        apex_size=m.get("apex_size"), surface_size=m.get("surface_size"),
                        grading_length=m["grading_length"], base_segments=b["segments"],
                        layers=_conforming_layers(scene))
    try:
        spec.validate()
    except MeshParameterError as exc:
        raise SceneError(f"mesh: {exc}") from None
    return spec


def material_from_scene(scene: dict) -> MohrCoulomb:
    m = scene["material"]
    try:
        return MohrCoulomb(E=m["E"], nu=m["nu"], cohesion=m["cohesion"], friction_deg=m["friction_deg"],
                           dilatancy_deg=m["dilatancy_deg"])
    except MaterialParameterError as exc:
        raise SceneError(f"material: {exc}") from None


def supports_for(spec: PileMeshSpec, condition: str, loaded_segment: int | None = None) -> tuple:
    """Supports of the pile; a ``loaded_segment`` gets its own support named "segment"
    (the same condition as the base), so that it can be released after gravity."""
    base = tuple(base_tags(spec))
    component = None if condition == "rough" else 1
    if loaded_segment is not None:
        seg = SEGMENT_TAG0 + loaded_segment
        supports = [DirichletSpec("base", component, facet_tags=tuple(t for t in base if t != seg)),
                    DirichletSpec("segment", component, facet_tags=(seg,))]
    else:
        supports = [DirichletSpec("base", component, facet_tags=base)]
    if spec.half:
        supports.append(DirichletSpec("axis", 0, facet_tags=(AXIS,)))
    elif condition == "frictionless":
        supports.append(DirichletSpec("apex", 0, point=(0.0, spec.height)))
    return tuple(supports)


def newton_from_scene(scene: dict) -> NewtonSettings:
    s = scene["solver"]
    return NewtonSettings(rtol=s["rtol"], atol=s["atol"], max_iterations=s["max_iterations"],
                          max_step_cuts=s["max_step_cuts"], linear_solver=s["linear_solver"],
                          viscous_continuation=s["viscous_continuation"],
                          dilatancy_continuation=s["dilatancy_continuation"],
                          stall_iterations=s["stall_iterations"],
                          nonlinear_solver=s.get("nonlinear_solver", "newton"),
                          petsc_options=s.get("petsc_options", {}))


def segment_direction(scene: dict) -> tuple[float, float]:
    """Unit direction (FE frame, y up) of the basal-segment force.

    "vertical": (0, 1). "yield": up along the near-vertical slip family of the analytic
    wedge at this slope (the passive root below repose, which the FE selects; vertical at
    repose). Its tilt t > 0 means the line's lower end is further from the axis, so going
    up it moves toward the axis: (-sign(x_segment) sin t, cos t)."""
    if scene["basal_segment"]["direction"] == "vertical":
        return (0.0, 1.0)
    from model.analysis import wedge_theory
    g, m = scene["geometry"], scene["material"]
    tilt = math.radians(wedge_theory.yield_tilt_deg(g["slope_deg"], m["friction_deg"], root="passive"))
    spec = mesh_spec_from_scene(scene)
    lo, hi = segment_span(spec, scene["basal_segment"]["segment"])
    if abs(lo + hi) < 1e-9 * spec.half_width:   # a segment centred on the axis: symmetric, vertical
        return (0.0, 1.0)
    side = math.copysign(1.0, lo + hi)
    return (-side * math.sin(tilt), math.cos(tilt))


def segment_span(spec: PileMeshSpec, index: int) -> tuple[float, float]:
    """x-range of base segment ``index`` (meshes/pile.py numbering, increasing x)."""
    start = 0.0 if spec.half else -spec.half_width
    width = spec.base_length / spec.base_segments
    return start + index * width, start + (index + 1) * width


def problem_from_scene(scene: dict) -> PileProblem:
    """Build and validate everything a run needs, before any meshing (raises SceneError)."""
    if "domain" in scene:
        raise SceneError("a domain.msh scene is not a pile: use model.runs.general_problem")
    spec = mesh_spec_from_scene(scene)
    try:
        wedge_direction = segment_direction(scene) if "basal_segment" in scene else None
    except ValueError as exc:  # e.g. the slope steeper than the friction angle
        raise SceneError(f"basal_segment.direction: {exc}") from None
    basal = None
    if "basal_segment" in scene:
        basal = {**scene["basal_segment"], "direction_vector": wedge_direction,
                 "span": segment_span(spec, scene["basal_segment"]["segment"])}
    loaded = scene["basal_segment"]["segment"] if "basal_segment" in scene else None
    return PileProblem(mesh_spec=spec, material=material_from_scene(scene),
                       supports=supports_for(spec, scene["base"]["condition"], loaded), newton=newton_from_scene(scene),
                       degree=scene["solver"]["degree"], steps=scene["loading"]["steps"],
                       unit_weight=scene["loading"]["unit_weight"], effects=tuple(scene["effects"]),
                       probe=scene.get("probe"), basal_segment=basal)
