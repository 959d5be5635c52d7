"""Mesh generation (gmsh) for the granular-pile computations.

See :mod:`meshes.pile` for the geometry, the physical-group conventions and
the cache of generated ``.msh`` files.
"""

from .pile import (
    AXIS,
    BASE,
    DOMAIN,
    LEFT_FLANK,
    MAX_CELLS,
    MESH_FORMAT_VERSION,
    RIGHT_FLANK,
    SEGMENT_TAG0,
    MeshParameterError,
    PileMeshSpec,
    base_tags,
    build_pile_model,
    default_cache_dir,
    facet_tags,
    gmsh_is_initialized,
    pile_msh_path,
    user_cache_dir,
)

__all__ = [
    "AXIS",
    "BASE",
    "DOMAIN",
    "LEFT_FLANK",
    "MAX_CELLS",
    "MESH_FORMAT_VERSION",
    "RIGHT_FLANK",
    "SEGMENT_TAG0",
    "MeshParameterError",
    "PileMeshSpec",
    "base_tags",
    "build_pile_model",
    "default_cache_dir",
    "facet_tags",
    "gmsh_is_initialized",
    "pile_msh_path",
    "user_cache_dir",
]
