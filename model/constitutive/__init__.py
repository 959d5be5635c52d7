"""The material law at a point: Mohr-Coulomb return map, ellipticity, strain-path driver (numpy only)."""
