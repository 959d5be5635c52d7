"""model.analysis.critical_force.half_plane_peak against a direct quadrature of the
Gaussian over the half-plane below a straight flank (independent of the erf formula) and
its two limits."""
import math

import numpy as np
import pytest

from model.analysis.critical_force import half_plane_peak


def quadrature_peak(force, radius, depth, n=2001):
    """F / (integral of the Gaussian over {s < depth}), s the distance from the centre
    toward the flank, by the trapezoidal rule on a square grid of +- 8 r."""
    s = np.linspace(-8 * radius, 8 * radius, n)
    a, b = np.meshgrid(s, s, indexing="ij")
    g = np.exp(-(a ** 2 + b ** 2) / (2 * radius ** 2)) * (a < depth)
    mass = np.trapz(np.trapz(g, s, axis=1), s)
    return force / mass


@pytest.mark.parametrize("radius, depth", [(0.03, 0.02), (0.06, 0.02), (0.03, 0.1), (0.05, 0.0)])
def test_matches_quadrature(radius, depth):
    assert half_plane_peak(1e-3, radius, depth) == pytest.approx(quadrature_peak(1e-3, radius, depth), rel=5e-3)


def test_limits():
    untruncated = 1e-3 / (2 * math.pi * 0.03 ** 2)
    assert half_plane_peak(1e-3, 0.03, 1.0) == pytest.approx(untruncated, rel=1e-12)
    assert half_plane_peak(1e-3, 0.03, 0.0) == pytest.approx(2 * untruncated, rel=1e-12)


def test_bad_input():
    with pytest.raises(ValueError):
        half_plane_peak(1e-3, 0.0, 0.1)
    with pytest.raises(ValueError):
        half_plane_peak(1e-3, 0.03, -0.1)
