r"""Checks of a finite-element pile against the analytic plastic wedge.

Pure numpy post-processing of a run folder written by ``python -m model run``
(``stress_qp.npz`` + ``summary.json``); no dolfinx.  The analytic side is
:mod:`model.analysis.wedge_theory`, used as is.

Frames and sign conventions
---------------------------
* FE frame (the input arrays): ``x`` horizontal, pile axis at x = 0; ``y``
  vertical UP, base y = 0, apex (0, H); stresses TENSION positive, stored as
  ``[sxx, syy, szz, sxy]``.  The arrays cover the whole pile (a half-pile run
  is mirrored by the writer, so every point appears twice, once per flank;
  this doubles all weights uniformly and changes no ratio below).
* Paper frame (everything this module reports): ``r = |x|`` outward from the
  axis, ``z = H - y`` DOWN from the apex, COMPRESSION positive, stress triples
  ``[s_rr, s_rz, s_zz]``, converted by :func:`model.analysis.wedge_theory.fe_to_paper`
  (``s_rr = -sxx``, ``s_zz = -syy``, ``s_rz = sign(x) sxy``), and divided by
  the unit weight ``gamma = rho g`` so that the theory's ``rho g = 1`` holds:
  ``s = -sigma_FE / gamma``.  Lengths stay in the run's units; depths handed
  to or returned by the functions below are in units of ``H`` (``z / H``).
* ``theta`` = slope angle, ``phi`` = friction angle, ``t = tan(theta)``.  The
  right-flank free surface is ``z = r t``; the depth below the surface,
  measured vertically, is ``u = z - r t >= 0``.
* Scaling variable ``S = r / z`` (the paper's), in ``[0, S0]`` with
  ``S0 = 1/t`` on the surface; profiles are binned in the normalised
  ``S / S0 = r t / z`` in ``[0, 1]`` (0 on the axis, 1 on the surface).
* Sector angle around the apex, measured from the free surface inward:
  ``psi_s = atan2(z, r) - theta`` in degrees, from 0 (surface) to
  ``90 - theta`` (axis).  Note ``S / S0 = tan(theta) / tan(theta + psi_s)``.

The theory being tested (Narayan & Nagel, sec. 3)
--------------------------------------------------
If the stresses take the scaling form ``sigma_ij = z f_ij(r/z)`` then the
outermost region is plastic and there ``s_ij = k_ij u`` with ``k`` one of the
two roots of :func:`model.analysis.wedge_theory.wedge_k` (active or passive; they
coincide at theta = phi).  The slip-line family that is vertical at repose
then has the tilt :func:`model.analysis.wedge_theory.yield_tilt_deg`.  This module
measures, on the FE field:

1. :func:`self_similarity` - whether, and over which depth range, ``s / z``
   depends on ``S`` only;
2. :func:`outer_wedge`, :func:`wedge_by_depth` - the plastic sector attached to
   the free surface (and the separate plastic zone attached to the axis), per
   depth window;
3. :func:`fit_k` - the least-squares ``k`` of ``s_ij = k_ij u`` in the wedge
   and its distance to both roots;
4. :func:`yield_directions` - pointwise principal/slip-line directions and the
   tilt of the near-vertical family;
5. :func:`wedge_summary` - everything above for one run folder, JSON-ready.

Command line: ``python -m model.analysis.wedge_analysis RUN_DIR [--write]`` prints the
summary (``--write`` also stores it under ``"wedge"`` in the run's
``summary.json``).
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
from dataclasses import dataclass, field

import numpy as np

from model.analysis import wedge_theory as wt
from model.core.io import json_ready, write_json

__all__ = [
    "PileRun",
    "load_run",
    "run_from_arrays",
    "SelfSimilarity",
    "self_similarity",
    "WedgeRegion",
    "outer_wedge",
    "wedge_by_depth",
    "KFit",
    "fit_k",
    "k_by_sector",
    "YieldDirections",
    "yield_directions",
    "DEFAULT_DEPTHS",
    "DEFAULT_DEPTH_WINDOWS",
    "DEFAULT_DEPTH_WINDOW",
    "SENSITIVITY_DEPTHS",
    "match_root",
    "root_separation",
    "MATCH_RTOL",
    "LINEAR_RTOL",
    "wedge_summary",
    "json_ready",
]

#: Depths (z/H) at which sigma/z profiles are compared by default: geometric,
#: 24 values from 0.004 H to 0.85 H (ratio ~1.26 between neighbours).
DEFAULT_DEPTHS = tuple(float(v) for v in np.geomspace(0.004, 0.85, 24))

#: Edges (z/H) of the depth windows of the per-depth wedge structure.
DEFAULT_DEPTH_WINDOWS = (0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0)

#: Near-apex depth window (z/H) of the headline numbers; see :func:`wedge_summary`
#: for the justification (self-similarity of the outer profile, mesh resolution).
DEFAULT_DEPTH_WINDOW = (0.01, 0.05)

#: Upper ends z_hi (z/H) of the windows [z_lo, z_hi) of ``window_sensitivity``.
SENSITIVITY_DEPTHS = (0.02, 0.05, 0.1, 0.2, 0.4, 1.0)

#: Two roots closer than this (relative) are reported as one double root.
DOUBLE_ROOT_RTOL = 1e-9

#: A fitted k is "on" a root when ||k - k_root|| / ||k_root|| <= MATCH_RTOL; otherwise
#: ``matched_root`` is None. Why 5 %: a k that close to one root is unambiguous as long
#: as the two roots are more than twice as far apart (2 x 5 %; they are 56 % apart or
#: more for theta <= 25 deg at phi = 30, :func:`root_separation` computes it), and a
#: k that is neither is reported as such instead of being forced onto the nearer root.
MATCH_RTOL = 0.05

#: The surface wedge ends where the stress stops being s = k u with ONE k: the
#: spread of the sector-by-sector k over the sector [0, psi), relative to |k|, must
#: stay <= LINEAR_RTOL (a plastic apex region can span the whole pile
#: while its stress drifts away from s = k u; see :func:`outer_wedge`). Less than half
#: of MATCH_RTOL, so that a field accepted as linear is not one whose k could be on
#: either side of the match tolerance because of the drift inside the sector.
LINEAR_RTOL = 0.02


# --------------------------------------------------------------------------
# data
# --------------------------------------------------------------------------
@dataclass
class PileRun:
    """Quadrature-point data of one run, in both frames.

    FE frame (as stored): ``x`` (N, 2), ``stress`` (N, 4) tension positive
    ``[sxx, syy, szz, sxy]``, ``plastic`` (N,) bool (at yield at the final
    state), ``weight`` (N,) quadrature weight * |J| (an area).

    Paper frame (derived, see the module docstring): ``r``, ``z`` (N,),
    ``s`` (N, 3) ``[s_rr, s_rz, s_zz]`` compression positive divided by
    ``unit_weight`` (so rho g = 1), ``u = z - r tan(theta)`` and ``psi_s``
    (degrees from the free surface towards the axis).
    """

    x: np.ndarray
    stress: np.ndarray
    plastic: np.ndarray
    weight: np.ndarray
    slope_deg: float
    friction_deg: float
    height: float
    unit_weight: float
    parameters: dict = field(default_factory=dict)
    run_dir: str | None = None
    r: np.ndarray = field(init=False, repr=False)
    z: np.ndarray = field(init=False, repr=False)
    s: np.ndarray = field(init=False, repr=False)
    u: np.ndarray = field(init=False, repr=False)
    psi_s: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.x = np.asarray(self.x, dtype=float)
        self.stress = np.asarray(self.stress, dtype=float)
        self.plastic = np.asarray(self.plastic).astype(bool)
        self.weight = np.asarray(self.weight, dtype=float)
        n = self.x.shape[0]
        if self.x.shape != (n, 2) or self.stress.shape != (n, 4):
            raise ValueError(f"expected x (N,2) and stress (N,4), got {self.x.shape}, {self.stress.shape}")
        if self.plastic.shape != (n,) or self.weight.shape != (n,):
            raise ValueError("plastic and weight must have shape (N,)")
        if not (self.unit_weight > 0 and self.height > 0):
            raise ValueError("unit_weight and height must be positive")
        r, z, s = wt.fe_to_paper(self.x[:, 0], self.x[:, 1], self.stress, self.height)
        self.r, self.z = r, z
        self.s = s / float(self.unit_weight)
        t = math.tan(math.radians(self.slope_deg))
        self.u = z - r * t
        # angle below the horizontal, minus the slope; clip round-off outside [0, 90-theta]
        psi = np.rad2deg(np.arctan2(z, r)) - self.slope_deg
        self.psi_s = np.clip(psi, 0.0, 90.0 - self.slope_deg)

    @property
    def roots(self) -> wt.WedgeRoots:
        return wt.wedge_k(self.slope_deg, self.friction_deg)

    def depth_mask(self, window) -> np.ndarray:
        """Points with ``window[0] <= z/H < window[1]``."""
        lo, hi = window
        zh = self.z / self.height
        return (zh >= lo) & (zh < hi)


def run_from_arrays(x, stress, plastic, weight, slope_deg, friction_deg, height=1.0,
                    unit_weight=1.0, parameters=None) -> PileRun:
    """A :class:`PileRun` from arrays (FE frame, tension positive), e.g. synthetic data."""
    return PileRun(x=x, stress=stress, plastic=plastic, weight=weight, slope_deg=float(slope_deg),
                   friction_deg=float(friction_deg), height=float(height),
                   unit_weight=float(unit_weight), parameters=dict(parameters or {}))


def load_run(run_dir) -> PileRun:
    """Read ``stress_qp.npz`` and ``summary.json`` of a run folder.

    slope = parameters.geometry.slope_deg, phi = parameters.material.friction_deg,
    H = parameters.geometry.height, unit weight = parameters.loading.unit_weight.
    """
    run_dir = pathlib.Path(run_dir)
    summary = json.loads((run_dir / "summary.json").read_text())
    p = summary["parameters"]
    with np.load(run_dir / "stress_qp.npz") as d:
        arrays = {k: d[k] for k in ("x", "stress", "plastic", "weight")}
    run = run_from_arrays(**arrays, slope_deg=p["geometry"]["slope_deg"],
                          friction_deg=p["material"]["friction_deg"], height=p["geometry"]["height"],
                          unit_weight=p["loading"]["unit_weight"], parameters=p)
    run.run_dir = str(run_dir)
    return run


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def _wmean(values, w):
    sw = np.sum(w)
    return float(np.sum(w * values) / sw) if sw > 0 else float("nan")


def _wquantiles(values, w, qs):
    """Weighted quantiles (step interpolation of the weighted CDF)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return [float("nan")] * len(qs)
    order = np.argsort(values)
    v, cw = values[order], np.cumsum(np.asarray(w, dtype=float)[order])
    cw /= cw[-1]
    return [float(v[min(np.searchsorted(cw, q), v.size - 1)]) for q in qs]


# --------------------------------------------------------------------------
# 1. self-similarity
# --------------------------------------------------------------------------
@dataclass
class SelfSimilarity:
    """Result of :func:`self_similarity` (depths in units of H).

    ``profiles`` (n_depths, n_bins, 3): f_ij = s_ij / z (paper frame, rho g = 1)
    at the bin centres ``s_centres`` (values of S/S0); NaN where a bin has
    fewer than ``min_points`` points.  ``resolved`` (n_depths,): the band has
    at least ``min_coverage`` of its bins filled.  ``pairwise`` (n, n): the
    discrepancy D between the profiles of two depths (NaN if either is
    unresolved).  ``discrepancy`` (n,): D against ``ref_depth``.
    ``drift_per_efold`` (n-1,): ln(1 + D) between neighbouring depths per
    unit ln z (a local exponent, 0 when self-similar).
    ``depth_range``: [z_min, z_max] (band centres), or None.
    """

    depths: np.ndarray
    s_centres: np.ndarray
    profiles: np.ndarray
    n_points: np.ndarray
    resolved: np.ndarray
    pairwise: np.ndarray
    ref_index: int | None
    discrepancy: np.ndarray
    drift_per_efold: np.ndarray
    depth_range: list | None
    tol: float
    band: float
    s_min: float

    @property
    def ref_depth(self):
        return None if self.ref_index is None else float(self.depths[self.ref_index])

    def as_dict(self) -> dict:
        return {
            "depth_range": self.depth_range,
            "tol": self.tol,
            "band_relative_half_width": self.band,
            "ref_depth": self.ref_depth,
            "depths": self.depths,
            "resolved": self.resolved,
            "discrepancy_to_ref": self.discrepancy,
            "drift_per_efold": self.drift_per_efold,
            "pairwise": self.pairwise,
            "n_points": self.n_points,
            "s_min": self.s_min,
            "norm": "max over the S/S0 bins inside [s_min, 1] and components |f(z)-f(z_ref)| / max over the same |f(z_ref)|",
        }


def _binned_profile(S, g, w, edges, min_points):
    """Per-bin value of g(S) at the bin centre: weighted local linear fit.

    In each bin, fit g ~ a + b (S - S_c) by weighted least squares and return
    a (exact for any g linear within the bin, e.g. the wedge field and the
    elementwise-linear P2 stresses; second order otherwise).  Falls back to
    the weighted mean when the points in the bin span a negligible S range.
    Bins with fewer than ``min_points`` points give NaN.
    """
    nb = len(edges) - 1
    out = np.full((nb, g.shape[1]), np.nan)
    counts = np.zeros(nb, dtype=int)
    idx = np.clip(np.digitize(S, edges) - 1, 0, nb - 1)
    for b in range(nb):
        m = idx == b
        counts[b] = int(m.sum())
        if counts[b] < min_points:
            continue
        sc = 0.5 * (edges[b] + edges[b + 1])
        ds = S[m] - sc
        wb = w[m]
        a_mat = np.stack([np.ones_like(ds), ds], axis=1) * np.sqrt(wb)[:, None]
        rhs = g[m] * np.sqrt(wb)[:, None]
        spread = np.sqrt(_wmean(ds**2, wb) - _wmean(ds, wb) ** 2)
        if spread > 1e-3 * (edges[b + 1] - edges[b]):
            coef, *_ = np.linalg.lstsq(a_mat, rhs, rcond=None)
            out[b] = coef[0]
        else:
            out[b] = np.sum(wb[:, None] * g[m], axis=0) / np.sum(wb)
    return out, counts


def _profile_discrepancy(f, f_ref, min_coverage):
    """D = max_{bins, ij} |f - f_ref| / max_{bins, ij} |f_ref| over bins valid in both."""
    valid = np.all(np.isfinite(f), axis=1) & np.all(np.isfinite(f_ref), axis=1)
    if valid.mean() < min_coverage:
        return float("nan")
    scale = np.max(np.abs(f_ref[valid]))
    if scale == 0:
        return float("nan")
    return float(np.max(np.abs(f[valid] - f_ref[valid])) / scale)


def self_similarity(run: PileRun, depths=DEFAULT_DEPTHS, band=0.1, n_bins=20, tol=0.01,
                    ref_depth=None, s_min=0.0, min_points=3, min_coverage=0.9) -> SelfSimilarity:
    r"""Test the scaling form sigma_ij = z f_ij(r/z) on the FE field.

    Under the scaling form, f_ij = s_ij / z (paper frame, compression
    positive, rho g = 1) is a function of S = r/z only.  For each depth z_k
    (in units of H) take the band of points with ``|z - z_k| <= band * z_k``
    (relative half-width ``band``; under exact self-similarity the band width
    introduces no error because f depends on S only), bin them in
    S/S0 = r tan(theta)/z over [0, 1] in ``n_bins`` equal bins and evaluate
    f_ij at the bin centres by a weighted local linear fit
    (:func:`_binned_profile`).  Only bins lying entirely in ``S/S0 >= s_min``
    are compared (``s_min = 0``: the whole profile, axis to surface; a larger
    ``s_min`` restricts the test to the outer part, e.g. the wedge).  A depth
    is *resolved* when at least ``min_coverage`` of the compared bins contain
    ``min_points`` points or more (near the apex the mesh may not resolve a
    band at all).

    Discrepancy of depth a against depth b (scale-free, b the reference)::

        D(a, b) = max_{bins, ij} |f_ij(z_a, S) - f_ij(z_b, S)|
                  / max_{bins, ij} |f_ij(z_b, S)|

    over the compared bins filled at both depths.

    Reference depth: ``ref_depth`` if given (nearest listed depth), else the
    SHALLOWEST resolved depth: the scaling form is the apex asymptotics of
    the pile (the only other length is H; with c = 0 the stresses are
    homogeneous of degree 1 in gravity), so the profile closest to the apex
    that the mesh resolves is the reference.  Self-similar depth range: the
    contiguous run of resolved depths containing the reference with
    ``D(z_k, z_ref) <= tol``; ``depth_range = [z_first, z_last]`` (band
    centres, in H) if it holds two depths or more, else None.  (Agreement of
    neighbouring depths far from the apex, where a drifting profile happens
    to be stationary, is not the scaling form and is not reported as a
    range; it is visible in ``pairwise``/``drift_per_efold``.)

    Also returned: ``pairwise[a, b] = D(a, b)`` and
    ``drift_per_efold[k] = ln(1 + D(z_{k+1}, z_k)) / ln(z_{k+1}/z_k)``, a
    local exponent: a profile f = s/z that grows like z^n gives n, so 0 for
    an exactly self-similar field and 1 for sigma = z^2 g(r/z); small values
    are the relative change of the profile per e-fold of depth.
    """
    depths = np.asarray(depths, dtype=float)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    compared = edges[:-1] >= s_min - 1e-12
    t = math.tan(math.radians(run.slope_deg))
    zh = run.z / run.height
    nd = len(depths)
    profiles = np.full((nd, n_bins, 3), np.nan)
    counts = np.zeros((nd, n_bins), dtype=int)
    for k, zk in enumerate(depths):
        m = (np.abs(zh - zk) <= band * zk) & (run.z > 0)
        if not np.any(m):
            continue
        S = np.clip(run.r[m] * t / run.z[m], 0.0, 1.0)
        g = run.s[m] / run.z[m][:, None]
        profiles[k], counts[k] = _binned_profile(S, g, run.weight[m], edges, min_points)
    cmp_profiles = profiles[:, compared]
    filled = np.all(np.isfinite(cmp_profiles), axis=2)
    resolved = filled.mean(axis=1) >= min_coverage if compared.any() else np.zeros(nd, bool)
    pair = np.full((nd, nd), np.nan)
    for a in range(nd):
        for b in range(nd):
            if resolved[a] and resolved[b]:
                pair[a, b] = _profile_discrepancy(cmp_profiles[a], cmp_profiles[b], min_coverage)
    res_idx = np.flatnonzero(resolved)
    if ref_depth is not None:
        ref_index = int(np.argmin(np.abs(np.log(depths / float(ref_depth)))))
    else:
        ref_index = int(res_idx[0]) if res_idx.size else None
    depth_range = None
    if ref_index is not None and resolved[ref_index]:
        lo = hi = ref_index
        while lo - 1 >= 0 and resolved[lo - 1] and pair[lo - 1, ref_index] <= tol:
            lo -= 1
        while hi + 1 < nd and resolved[hi + 1] and pair[hi + 1, ref_index] <= tol:
            hi += 1
        if hi > lo:
            depth_range = [float(depths[lo]), float(depths[hi])]
    disc = np.full(nd, np.nan) if ref_index is None else pair[:, ref_index].copy()
    drift = np.array([math.log1p(pair[k + 1, k]) / math.log(depths[k + 1] / depths[k])
                      for k in range(nd - 1)])
    return SelfSimilarity(depths=depths, s_centres=centres, profiles=profiles,
                          n_points=counts.sum(axis=1), resolved=resolved, pairwise=pair,
                          ref_index=ref_index, discrepancy=disc, drift_per_efold=drift,
                          depth_range=depth_range, tol=tol, band=band, s_min=float(s_min))


# --------------------------------------------------------------------------
# 2. the plastic wedge at the free surface
# --------------------------------------------------------------------------
@dataclass
class WedgeRegion:
    """Plastic structure of one depth window (see :func:`outer_wedge`).

    Angles in degrees, psi_s from the free surface (0) to the axis (90 - theta).
    ``fractions[i]``: plastic weight fraction of sector i (NaN if empty).
    ``opening_angle_deg``: outer edge of the surface wedge, the
    surface-attached run of plastic sectors that carry one linear field s = k u
    (0 if none); ``plastic_angle_deg``: outer edge of the surface-attached
    plastic run alone (>= the opening angle).  ``axis_zone_deg``: angular width of the plastic run attached
    to the axis side (last sectors), 0 if none.  ``resolved``: every sector
    holds at least ``min_points`` points.
    """

    depth_window: tuple
    sector_edges_deg: np.ndarray
    fractions: np.ndarray
    n_points: np.ndarray
    threshold: float
    exists: bool
    opening_angle_deg: float
    axis_zone_deg: float
    resolved: bool
    plastic_angle_deg: float = float("nan")
    k_dispersion: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def mask(self, run: PileRun) -> np.ndarray:
        """Points of the detected wedge: in the depth window and 0 <= psi_s < opening angle."""
        if not self.exists:
            return np.zeros(run.z.shape, dtype=bool)
        return run.depth_mask(self.depth_window) & (run.psi_s < self.opening_angle_deg)

    def as_dict(self) -> dict:
        return {
            "depth_window": list(self.depth_window),
            "exists": self.exists,
            "opening_angle_deg": self.opening_angle_deg if self.exists else None,
            "plastic_angle_deg": self.plastic_angle_deg,
            "axis_zone_deg": self.axis_zone_deg,
            "resolved": self.resolved,
            "sector_edges_deg": self.sector_edges_deg,
            "k_dispersion": self.k_dispersion,
            "plastic_fraction": self.fractions,
            "n_points": self.n_points,
        }


def outer_wedge(run: PileRun, depth_window=DEFAULT_DEPTH_WINDOW, sector_width_deg=2.0,
                threshold=0.5, min_points=3, linear_rtol=LINEAR_RTOL, max_gap=2) -> WedgeRegion:
    r"""Plastic sector attached to the free surface, within a depth window.

    Around the apex, the angle from the free surface towards the axis is
    ``psi_s = atan2(z, r) - theta`` in [0, 90 - theta].  It is divided into
    equal sectors of about ``sector_width_deg`` (exactly (90 - theta)/n).
    Within the depth window ``z/H in [z_lo, z_hi)``, the plastic fraction of
    sector i is::

        F_i = sum_{p in sector i, window} w_p * plastic_p / sum_{same p} w_p

    (w = quadrature weight * |J|, i.e. area fraction at yield).
    Criterion: the wedge is the contiguous run of sectors starting at the
    free surface (sector 0) with ``F_i > threshold`` (default 0.5: most of
    the sector's area at yield).  ``exists`` iff ``F_0 > threshold``;
    ``opening_angle_deg`` = outer edge of the last sector of that run (so it
    is resolved to one sector width).  The same rule applied from the axis
    side (last sector inward) gives ``axis_zone_deg``, the angular width of a
    plastic zone attached to the axis (reported, not part of the wedge).
    Empty sectors (F = NaN) end a run.

    Sectors in the skin, within one element of the surface (the median
    element size sqrt(6 w) of the window's points as an angle at the window's
    mid depth sqrt(z_lo z_hi)), do not end the run while they are below the
    threshold: a sector narrower than the surface elements holds only their
    outermost points. Beyond the skin, after a first sector above the
    threshold, the run ends before the first ``max_gap`` consecutive sectors with F_i <=
    threshold (default 2: one such sector, which holds only a dozen points
    when the sectors are narrower than the elements, does not end it);
    ``plastic_angle_deg`` is the outer edge of its last sector above the
    threshold, and the run must be above the threshold as a whole.

    That plastic run alone is not the wedge when the whole apex region is at
    yield: the wedge is where the stress has the linear form s = k u of the
    theory, with one k. With k_i the least-squares k of sector i alone and
    W_i = sum_{p in i} w_p u_p^2 its weight in a fit (:func:`fit_k`), the
    spread of the sectors' k over [0, edge_{j+1}) is::

        D_j = sqrt( sum_{i<=j} W_i ||k_i - kbar||^2 / (sum_{i<=j} W_i ||kbar||^2) ),
        kbar = sum_{i<=j} W_i k_i / sum_{i<=j} W_i  (= the fit over the union)

    (the part of the fit residual that a change of k across the sector
    makes; the pointwise scatter of the FE stress inside a sector does not
    enter). The opening angle is the outer edge of the widest [0, edge_{j+1})
    inside the plastic run with D_j <= ``linear_rtol``, a sector j above the
    threshold and a cumulative fraction above it (``k_dispersion[j]`` = D_j;
    NaN beyond the plastic run). ``linear_rtol = None`` switches the linear
    test off (the wedge is then the plastic run).
    """
    span = 90.0 - run.slope_deg
    n = max(1, int(round(span / float(sector_width_deg))))
    edges = np.linspace(0.0, span, n + 1)
    m = run.depth_mask(depth_window)
    idx = np.clip(np.digitize(run.psi_s[m], edges) - 1, 0, n - 1)
    w = run.weight[m]
    wp = w * run.plastic[m]
    tot = np.bincount(idx, weights=w, minlength=n)
    pls = np.bincount(idx, weights=wp, minlength=n)
    cnt = np.bincount(idx, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(tot > 0, pls / np.where(tot > 0, tot, 1.0), np.nan)
    above = np.where(np.isfinite(frac), frac > threshold, False)
    n_axis = int(np.argmin(above[::-1])) if not above.all() else n
    # the surface-attached plastic run. Its first sectors, within one element of the
    # surface (the skin), may be partly below the threshold: a sector narrower than the
    # surface elements holds only their outermost points. Element size from the
    # quadrature weights (3 points per P2 cell: area ~ 3 w, size ~ sqrt(2 area)), as an
    # angle at the window's mid depth
    sizes = np.sqrt(6.0 * w)
    z_mid = math.sqrt(max(depth_window[0], 1e-12) * depth_window[1]) * run.height
    skin_deg = math.degrees(float(np.median(sizes)) / z_mid) if sizes.size else 0.0
    n_skin = min(n, int(math.ceil(skin_deg / (edges[1] - edges[0]) - 1e-9)))
    n_plastic, gap, seen = 0, 0, False
    for i in range(n):
        if not np.isfinite(frac[i]):
            break
        if above[i]:
            seen, gap, n_plastic = True, 0, i + 1
            continue
        if i < n_skin:
            continue
        gap += 1
        if gap >= max_gap or not seen:
            break
    with np.errstate(invalid="ignore", divide="ignore"):
        cumulative = np.cumsum(pls) / np.where(np.cumsum(tot) > 0, np.cumsum(tot), 1.0)
    if n_plastic == 0 or not cumulative[n_plastic - 1] > threshold:
        n_plastic = 0
    n_surf = n_plastic
    dispersion = np.full(n, np.nan)   # spread of the sectors' k over [0, edge i+1)
    if n_plastic > 0 and linear_rtol is not None:
        n_surf = 0
        below = m & (run.u > 0)
        sector_of = np.clip(np.digitize(run.psi_s, edges) - 1, 0, n - 1)
        k_sector, w_sector = np.full((n_plastic, 3), np.nan), np.zeros(n_plastic)
        for i in range(n_plastic):
            sel = below & (sector_of == i)
            if sel.sum() >= min_points:
                w_u = run.weight[sel] * run.u[sel]
                w_sector[i] = float(np.sum(w_u * run.u[sel]))
                k_sector[i] = w_u @ run.s[sel] / w_sector[i]
        for i in range(n_plastic):
            ok = np.isfinite(k_sector[: i + 1, 0])
            if not ok.any():
                continue
            ks, ws = k_sector[: i + 1][ok], w_sector[: i + 1][ok]
            k_all = ws @ ks / ws.sum()
            dispersion[i] = float(math.sqrt(ws @ np.sum((ks - k_all) ** 2, axis=1) / (ws.sum() * k_all @ k_all)))
            if dispersion[i] <= linear_rtol and cumulative[i] > threshold and above[i]:
                n_surf = i + 1
    return WedgeRegion(depth_window=tuple(float(v) for v in depth_window), sector_edges_deg=edges,
                       fractions=frac, n_points=cnt, threshold=float(threshold), exists=n_surf > 0,
                       opening_angle_deg=float(edges[n_surf]), axis_zone_deg=float(span - edges[n - n_axis]),
                       resolved=bool(np.all(cnt >= min_points)), plastic_angle_deg=float(edges[n_plastic]),
                       k_dispersion=dispersion)


# --------------------------------------------------------------------------
# 3. k of the linear form
# --------------------------------------------------------------------------
@dataclass
class KFit:
    """Result of :func:`fit_k` (paper frame, compression positive, rho g = 1)."""

    k_fe: np.ndarray
    k_active: np.ndarray
    k_passive: np.ndarray
    rel_to_active: float
    rel_to_passive: float
    matched_root: str | None
    k_rel_error: float
    n_points: int
    area: float
    residual_rms_rel: float
    residual_quantiles: list
    root_residual_quantiles: list
    mc_ratio_mean: float
    plastic_fraction: float

    def as_dict(self) -> dict:
        return {
            "k_fe": self.k_fe, "k_active": self.k_active, "k_passive": self.k_passive,
            "rel_to_active": self.rel_to_active, "rel_to_passive": self.rel_to_passive,
            "matched_root": self.matched_root, "k_rel_error": self.k_rel_error,
            "n_points": self.n_points, "area_over_H2": self.area,
            "residual_rms_rel": self.residual_rms_rel,
            "residual_rel_q50_q95_max": self.residual_quantiles,
            "root_residual_rel_q50_q95_max": self.root_residual_quantiles,
            "mc_ratio_mean": self.mc_ratio_mean, "plastic_fraction": self.plastic_fraction,
        }


def _nan_fit(run, n=0):
    roots = run.roots
    nan3 = np.full(3, np.nan)
    return KFit(nan3, roots.active, roots.passive, float("nan"), float("nan"), None, float("nan"), n,
                0.0, float("nan"), [float("nan")] * 3, [float("nan")] * 3, float("nan"), float("nan"))


def root_separation(roots: wt.WedgeRoots) -> float:
    """||k_passive - k_active|| / max(||k_active||, ||k_passive||): how far apart the
    two roots are, relative (0 at repose)."""
    return float(np.linalg.norm(roots.passive - roots.active)
                 / max(np.linalg.norm(roots.active), np.linalg.norm(roots.passive)))


def match_root(k, roots: wt.WedgeRoots, rtol=MATCH_RTOL):
    """The analytic root k is on, in relative norm ||k - k_root|| / ||k_root||.

    Returns (name, error, rel_to_active, rel_to_passive): error is the distance
    to the NEAREST root; name is that root ('active', 'passive', or 'double'
    when the roots coincide: theta = phi, relative separation <
    DOUBLE_ROOT_RTOL) when error <= ``rtol`` (default :data:`MATCH_RTOL`), None
    when neither root is that close or k is not finite (``rtol = None``: always
    the nearest).
    """
    k = np.asarray(k, dtype=float)
    ea = float(np.linalg.norm(k - roots.active) / np.linalg.norm(roots.active))
    ep = float(np.linalg.norm(k - roots.passive) / np.linalg.norm(roots.passive))
    if not np.all(np.isfinite(k)):
        return None, float("nan"), ea, ep
    if np.linalg.norm(roots.active - roots.passive) <= DOUBLE_ROOT_RTOL * np.linalg.norm(roots.active):
        name, err = "double", ea
    else:
        name, err = ("active", ea) if ea <= ep else ("passive", ep)
    if rtol is not None and not err <= rtol:
        name = None
    return name, err, ea, ep


def fit_k(run: PileRun, region) -> KFit:
    r"""Least-squares wedge coefficients over a set of quadrature points.

    Model (paper frame, compression positive, rho g = 1, u = z - r tan theta)::

        s_ij(p) = k_ij u_p ,   ij in (rr, rz, zz)

    Weighted least squares with the quadrature weights w_p, component by
    component (the three fits are independent)::

        k_ij = sum_p w_p u_p s_ij(p) / sum_p w_p u_p^2

    Compared with both roots of :func:`model.analysis.wedge_theory.wedge_k`:
    ``rel_to_root = ||k_fe - k_root|| / ||k_root||`` (Euclidean norm of the
    triple); ``k_rel_error`` is the distance to the nearer root and
    ``matched_root`` that root ('double' at repose) when it is within
    :data:`MATCH_RTOL`, else None (:func:`match_root`).

    Pointwise residual of the linear form, relative::

        e_p = ||s(p) - k_fe u_p|| / (||k_fe|| u_p)

    reported as weighted quantiles (median, 95 %, max) together with
    ``residual_rms_rel = sqrt(sum w ||s - k_fe u||^2 / sum w ||s||^2)``; the
    same e_p with the matched analytic root instead of k_fe is
    ``root_residual_quantiles``.  Also the weighted mean of the mobilised
    Mohr-Coulomb ratio m / sin(phi) (1 = at yield) and the plastic area
    fraction in the region.

    ``region``: a boolean mask (N,) or a :class:`WedgeRegion`.
    """
    mask = region.mask(run) if isinstance(region, WedgeRegion) else np.asarray(region, dtype=bool)
    mask = mask & (run.u > 0)
    if mask.sum() < 3:
        return _nan_fit(run, int(mask.sum()))
    w, u, s = run.weight[mask], run.u[mask], run.s[mask]
    k = (w * u) @ s / np.sum(w * u * u)
    roots = run.roots
    name, err, ea, ep = match_root(k, roots)
    res = s - u[:, None] * k
    e_p = np.linalg.norm(res, axis=1) / (np.linalg.norm(k) * u)
    k_root = roots.active if ea <= ep else roots.passive   # (the nearest, matched or not)
    e_root = np.linalg.norm(s - u[:, None] * k_root, axis=1) / (np.linalg.norm(k_root) * u)
    rms = math.sqrt(np.sum(w * np.sum(res**2, axis=1)) / np.sum(w * np.sum(s**2, axis=1)))
    mc = wt.mohr_coulomb_ratio(s, run.friction_deg)
    mc_ok = np.isfinite(mc)
    return KFit(k_fe=k, k_active=roots.active, k_passive=roots.passive, rel_to_active=ea,
                rel_to_passive=ep, matched_root=name, k_rel_error=err, n_points=int(mask.sum()),
                area=float(np.sum(w) / run.height**2), residual_rms_rel=rms,
                residual_quantiles=_wquantiles(e_p, w, [0.5, 0.95, 1.0]),
                root_residual_quantiles=_wquantiles(e_root, w, [0.5, 0.95, 1.0]),
                mc_ratio_mean=_wmean(mc[mc_ok], w[mc_ok]), plastic_fraction=_wmean(run.plastic[mask], w))


def k_by_sector(run: PileRun, region: WedgeRegion, root: str | None = None) -> dict:
    """:func:`fit_k` sector by sector across the detected wedge (same depth window).

    Shows where across the wedge (surface -> wedge boundary) the linear form
    holds: for each sector i of ``region`` with psi_s below the opening
    angle, ``k_i`` fitted over that sector only and
    ``rel_error_i = ||k_i - k_root|| / ||k_root||`` against ``root`` (default:
    the root matched by the fit over the whole wedge; 'double' -> either).
    Returns JSON-ready lists keyed by ``sector_edges_deg`` (the lower/upper
    edges), ``k_fe``, ``rel_error``, ``n_points``.
    """
    out = {"sector_lower_deg": [], "sector_upper_deg": [], "k_fe": [], "rel_error": [], "n_points": []}
    if not region.exists:
        return out
    if root is None:
        root = fit_k(run, region).matched_root
    if root is None:
        return out
    k_root = getattr(run.roots, "active" if root == "double" else root)
    window = run.depth_mask(region.depth_window)
    edges = region.sector_edges_deg
    for lo, hi in zip(edges[:-1], edges[1:]):
        if lo >= region.opening_angle_deg - 1e-12:
            break
        m = window & (run.psi_s >= lo) & (run.psi_s < hi)
        f = fit_k(run, m)
        out["sector_lower_deg"].append(float(lo))
        out["sector_upper_deg"].append(float(hi))
        out["k_fe"].append(f.k_fe)
        out["rel_error"].append(float(np.linalg.norm(f.k_fe - k_root) / np.linalg.norm(k_root)))
        out["n_points"].append(f.n_points)
    return json_ready(out)


# --------------------------------------------------------------------------
# 4. slip-line directions
# --------------------------------------------------------------------------
@dataclass
class YieldDirections:
    """Result of :func:`yield_directions` (degrees from the downward vertical,
    positive = tilted outward, as in :func:`model.analysis.wedge_theory.yield_tilt_deg`)."""

    tilt_mean_deg: float
    tilt_std_deg: float
    tilt_quantiles_deg: list
    major_mean_deg: float
    tilt_analytic_deg: float | None
    major_analytic_deg: float | None
    root: str | None
    n_points: int
    tilt: np.ndarray = field(repr=False)
    major: np.ndarray = field(repr=False)

    def as_dict(self) -> dict:
        return {
            "tilt_fe_mean_deg": self.tilt_mean_deg, "tilt_fe_std_deg": self.tilt_std_deg,
            "tilt_fe_q05_q50_q95_deg": self.tilt_quantiles_deg,
            "major_fe_mean_deg": self.major_mean_deg,
            "tilt_analytic_deg": self.tilt_analytic_deg, "major_analytic_deg": self.major_analytic_deg,
            "root": self.root, "n_points": self.n_points,
        }


def yield_directions(run: PileRun, region, root: str | None = None) -> YieldDirections:
    r"""FE principal directions and slip-line tilt in a region, vs the analytic root.

    Pointwise, from the FE stress in the paper frame
    (:func:`model.analysis.wedge_theory.principal_stresses` and
    :func:`model.analysis.wedge_theory.slip_line_angles_deg`)::

        alpha = 0.5 atan2(2 s_rz, s_zz - s_rr)      (major compression)
        tilt  = alpha - (45 - phi/2)                 (the 'minus' family)

    angles from the DOWNWARD vertical, positive = the line's lower end is
    further from the axis (tilted outward), in (-90, 90]; ``tilt`` is the
    family that is vertical at repose, the one returned by
    :func:`model.analysis.wedge_theory.yield_tilt_deg`.  (These are slip lines only
    where the Mohr-Coulomb criterion is saturated; in the wedge it is.)
    Weighted mean, weighted standard deviation and weighted 5/50/95 %
    quantiles over the region (weights = quadrature weights).  The analytic
    reference is ``yield_tilt_deg(theta, phi, root)`` and the major direction
    of the root's k, for ``root`` ('active', 'passive' or 'double'; None ->
    no analytic value).  Angles do not approach the +/-90 wrap in the wedge
    (|tilt| < 45 + phi/2), so plain averages are used.
    """
    mask = region.mask(run) if isinstance(region, WedgeRegion) else np.asarray(region, dtype=bool)
    s, w = run.s[mask], run.weight[mask]
    tilt = wt.slip_line_angles_deg(s, run.friction_deg).minus_deg
    major = wt.principal_stresses(s).major_angle_from_vertical_deg
    if root is not None:
        rname = "active" if root == "double" else root
        tilt_an = wt.yield_tilt_deg(run.slope_deg, run.friction_deg, rname)
        major_an = float(wt.principal_stresses(getattr(run.roots, rname)).major_angle_from_vertical_deg)
    else:
        tilt_an = major_an = None
    if mask.sum() == 0:
        nan = float("nan")
        return YieldDirections(nan, nan, [nan] * 3, nan, tilt_an, major_an, root, 0, tilt, major)
    mean = _wmean(tilt, w)
    std = math.sqrt(max(_wmean((tilt - mean) ** 2, w), 0.0))
    return YieldDirections(tilt_mean_deg=mean, tilt_std_deg=std,
                           tilt_quantiles_deg=_wquantiles(tilt, w, [0.05, 0.5, 0.95]),
                           major_mean_deg=_wmean(major, w), tilt_analytic_deg=tilt_an,
                           major_analytic_deg=major_an, root=root, n_points=int(mask.sum()),
                           tilt=tilt, major=major)


# --------------------------------------------------------------------------
# 5. per-depth structure and the summary
# --------------------------------------------------------------------------
def wedge_by_depth(run: PileRun, edges=DEFAULT_DEPTH_WINDOWS, sector_width_deg=2.0, threshold=0.5):
    """:func:`outer_wedge`, :func:`fit_k` and :func:`yield_directions` per depth window.

    Windows ``[edges[i], edges[i+1])`` in z/H.  Each window has its own
    detected wedge (its own opening angle), so the thinning of the surface
    sector with depth and the axis/base zone are shown window by window, not
    averaged.  Returns a list of JSON-ready dicts.
    """
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        region = outer_wedge(run, (lo, hi), sector_width_deg, threshold)
        fit = fit_k(run, region)
        yd = yield_directions(run, region, fit.matched_root)
        rows.append({
            "depth_window": [float(lo), float(hi)],
            "n_points": int(run.depth_mask((lo, hi)).sum()),
            "resolved": region.resolved,
            "exists": region.exists,
            "opening_angle_deg": region.opening_angle_deg if region.exists else None,
            "axis_zone_deg": region.axis_zone_deg,
            "plastic_fraction_by_sector": region.fractions,
            "k_fe": fit.k_fe, "matched_root": fit.matched_root, "k_rel_error": fit.k_rel_error,
            "rel_to_active": fit.rel_to_active, "rel_to_passive": fit.rel_to_passive,
            "residual_rel_q50_q95_max": fit.residual_quantiles,
            "tilt_fe_deg": yd.tilt_mean_deg, "tilt_fe_std_deg": yd.tilt_std_deg,
            "tilt_analytic_deg": yd.tilt_analytic_deg,
        })
    return rows


def _region_numbers(run, window, sector_width_deg, threshold):
    region = outer_wedge(run, window, sector_width_deg, threshold)
    fit = fit_k(run, region)
    yd = yield_directions(run, region, fit.matched_root)
    return region, fit, yd


def wedge_summary(run_dir, depth_window=None, sector_width_deg=2.0, threshold=0.5,
                  self_similarity_tol=0.01, depth_windows=DEFAULT_DEPTH_WINDOWS,
                  sensitivity_depths=SENSITIVITY_DEPTHS) -> dict:
    r"""The wedge checks of one run folder (or a :class:`PileRun`), as a JSON-ready dict.

    Headline sampling region: the wedge detected by :func:`outer_wedge`
    (sectors of ``sector_width_deg``, plastic-fraction ``threshold``) in the
    near-apex depth window ``depth_window`` (z/H), default
    :data:`DEFAULT_DEPTH_WINDOW` = [0.01, 0.05).  Why this window: the
    analytic wedge follows from the scaling form, which is the apex
    asymptotics, so the test belongs near the apex; the upper end 0.05 H is
    where the OUTER part of the sigma/z profile stops being self-similar on
    the refined meshes measured (it agrees to < 1 % between depths up to
    ~0.04 H and then changes by 10-30 % per depth step as the surface sector
    thins); the lower end 0.01 H is the shallowest depth the default meshes
    resolve (bands above it hold fewer than ~3 points per S bin).  The
    window is NOT adjusted per run; instead the summary reports, for the run
    itself, ``outer_self_similarity`` (the self-similarity test restricted to
    the S range of the detected wedge) so that the window can be checked
    against the run's own self-similar range, plus ``by_depth`` (each depth
    window on its own) and ``window_sensitivity`` (windows [0.01 H, z_hi)
    for growing z_hi, up to the whole flank), which show how k and the tilt
    depend on the window.

    Keys (for summary.json under "wedge"): ``exists``, ``opening_angle_deg``,
    ``self_similar_depth_range`` (whole-profile test of
    :func:`self_similarity`, [z_min, z_max] / H or None), ``k_fe``,
    ``k_active``, ``k_passive`` (``[k_rr, k_rz, k_zz]``, compression
    positive, rho g = 1), ``matched_root`` ('active', 'passive' or 'double'
    at repose; None when neither root is within ``match_rtol`` =
    :data:`MATCH_RTOL`), ``k_rel_error`` (to the nearer root),
    ``k_rel_error_to`` ({"active": ..., "passive": ...}), ``tilt_fe_deg``
    (weighted mean in the wedge), ``tilt_analytic_deg`` (``yield_tilt_deg`` of
    the matched root), ``tilt_analytic_deg_of`` (of both roots),
    ``plastic_angle_deg`` (the surface-attached plastic run, which can be
    wider than the wedge: see :func:`outer_wedge`, ``linear_rtol``), and the
    detail: ``depth_window``, ``slope_deg``, ``friction_deg``, ``fit``
    (residuals of the linear form, MC ratio), ``directions`` (spread,
    quantiles), ``wedge_sectors`` (per-sector plastic fractions),
    ``k_by_sector`` (k fitted sector by sector across the wedge),
    ``self_similarity``, ``outer_self_similarity``, ``by_depth`` and
    ``window_sensitivity``.  NaN/inf are replaced by None.
    """
    run = run_dir if isinstance(run_dir, PileRun) else load_run(run_dir)
    window = tuple(DEFAULT_DEPTH_WINDOW if depth_window is None else depth_window)
    region, fit, yd = _region_numbers(run, window, sector_width_deg, threshold)
    ss = self_similarity(run, tol=self_similarity_tol)
    if region.exists:
        t = math.tan(math.radians(run.slope_deg))
        s_min = t / math.tan(math.radians(run.slope_deg + region.opening_angle_deg))
        ss_outer = self_similarity(run, tol=self_similarity_tol, s_min=s_min).as_dict()
    else:
        ss_outer = None
    sensitivity = []
    for z_hi in sensitivity_depths:
        if z_hi <= window[0]:
            continue
        reg, f, y = _region_numbers(run, (window[0], z_hi), sector_width_deg, threshold)
        sensitivity.append({"depth_window": [window[0], z_hi], "exists": reg.exists,
                            "opening_angle_deg": reg.opening_angle_deg if reg.exists else None,
                            "k_fe": f.k_fe, "matched_root": f.matched_root, "k_rel_error": f.k_rel_error,
                            "tilt_fe_deg": y.tilt_mean_deg, "tilt_fe_std_deg": y.tilt_std_deg,
                            "n_points": f.n_points})
    out = {
        # None, not False, when the surface sector of the depth window holds too few
        # quadrature points to tell (the mesh does not resolve the window)
        "exists": region.exists if region.n_points[0] >= 3 else None,
        "resolved": region.resolved,
        "opening_angle_deg": region.opening_angle_deg if region.exists else None,
        "self_similar_depth_range": ss.depth_range,
        "k_fe": fit.k_fe if region.exists else None,
        "k_active": fit.k_active,
        "k_passive": fit.k_passive,
        "matched_root": fit.matched_root,
        "match_rtol": MATCH_RTOL,
        "k_rel_error": fit.k_rel_error,
        "k_rel_error_to": {"active": fit.rel_to_active, "passive": fit.rel_to_passive},
        "tilt_fe_deg": yd.tilt_mean_deg,
        "tilt_analytic_deg": yd.tilt_analytic_deg,
        "tilt_analytic_deg_of": {root: wt.yield_tilt_deg(run.slope_deg, run.friction_deg, root)
                                 for root in ("active", "passive")},
        "plastic_angle_deg": region.plastic_angle_deg if region.n_points[0] >= 3 else None,
        "linear_rtol": LINEAR_RTOL,
        "depth_window": list(window),
        "slope_deg": run.slope_deg,
        "friction_deg": run.friction_deg,
        "fit": fit.as_dict(),
        "directions": yd.as_dict(),
        "wedge_sectors": region.as_dict(),
        "k_by_sector": k_by_sector(run, region, fit.matched_root),
        "self_similarity": ss.as_dict(),
        "outer_self_similarity": ss_outer,
        "by_depth": wedge_by_depth(run, depth_windows, sector_width_deg, threshold),
        "window_sensitivity": sensitivity,
    }
    return json_ready(out)


def _write_into_summary(run_dir: pathlib.Path, wedge: dict) -> None:
    path = run_dir / "summary.json"
    summary = json.loads(path.read_text())
    summary["wedge"] = wedge
    write_json(path, summary, indent=2)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m model.analysis.wedge_analysis", description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--window", nargs=2, type=float, metavar=("ZLO", "ZHI"), help="depth window in H")
    ap.add_argument("--write", action="store_true", help="store the result under 'wedge' in summary.json")
    ap.add_argument("--brief", action="store_true", help="print only the headline keys")
    args = ap.parse_args(argv)
    res = wedge_summary(args.run_dir, depth_window=args.window)
    if args.write:
        _write_into_summary(pathlib.Path(args.run_dir), res)
    shown = {k: v for k, v in res.items()
             if k not in ("self_similarity", "outer_self_similarity", "by_depth", "wedge_sectors")} \
        if args.brief else res
    print(json.dumps(shown, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
