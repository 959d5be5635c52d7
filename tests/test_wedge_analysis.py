"""Tests for model/analysis/wedge_analysis.py (FE pile vs the analytic plastic wedge).

Synthetic data sets are built in the PAPER frame (r outward, z down from the apex,
compression positive, rho g = 1) from model.analysis.wedge_theory and converted to the FE frame
(x, y up, tension positive, stress * unit weight) with paper_to_fe, on both flanks, so
that the analysis has to undo every convention to pass.  One test runs a coarse real FE
pile through the CLI.
"""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

from model.analysis import wedge_analysis as wa  # noqa: E402
from model.analysis.wedge_theory import paper_to_fe, wedge_k, wedge_stress, yield_tilt_deg  # noqa: E402

SLOPE, PHI = 20.0, 30.0
HEIGHT, GAMMA = 2.0, 2.5  # deliberately not 1: lengths in H, stresses / unit weight


def psi_s_deg(r, z, slope):
    return np.rad2deg(np.arctan2(z, r)) - slope


def synthetic_points(slope=SLOPE, n=60000, z_min=0.002, seed=0):
    """Random points filling the pile triangle, denser towards the apex.

    z/H log-uniform in [z_min, 1], S/S0 = r tan(theta)/z uniform in [0, 1]; the
    weight is the inverse sampling density (area per point), ~ z^2.
    """
    rng = np.random.default_rng(seed)
    zh = np.exp(rng.uniform(np.log(z_min), 0.0, n))
    z = HEIGHT * zh
    r = rng.uniform(0.0, 1.0, n) * z / math.tan(math.radians(slope))
    weight = z**2 * np.log(1.0 / z_min) / math.tan(math.radians(slope)) / n
    side = rng.choice([-1.0, 1.0], n)
    return r, z, weight, side


def synthetic_run(root="passive", slope=SLOPE, phi=PHI, wedge_deg=15.0, axis_zone_deg=0.0,
                  field="wedge", seed=0):
    """FE-frame data of the analytic wedge field; plastic flag set for psi_s < wedge_deg
    (and, if axis_zone_deg > 0, within axis_zone_deg of the axis).

    field: 'wedge'   s = k (z - r tan theta)             (self-similar, f linear in S)
           'z2'      s = k (z - r tan theta) z / H       (sigma = z^2 g(r/z), not self-similar)
           'kinked'  s = k u (1 + max(0, z/H - 0.1))     (self-similar only for z < 0.1 H)
           'core'    s = k u (z/H)^(0.4 max(0, 0.5 - S/S0))  (self-similar only for S/S0 >= 0.5)
    """
    k = getattr(wedge_k(slope, phi), root)
    r, z, weight, side = synthetic_points(slope, seed=seed)
    s = wedge_stress(k, r, z, slope)
    if field == "z2":
        s = s * (z / HEIGHT)[:, None]
    elif field == "kinked":
        s = s * (1.0 + np.maximum(0.0, z / HEIGHT - 0.1))[:, None]
    elif field == "core":
        s_norm = r * math.tan(math.radians(slope)) / z
        s = s * ((z / HEIGHT) ** (0.4 * np.maximum(0.0, 0.5 - s_norm)))[:, None]
    x, y, stress = paper_to_fe(r, z, GAMMA * s, HEIGHT, side=side, szz=0.0)
    psi = psi_s_deg(r, z, slope)
    plastic = psi < wedge_deg
    if axis_zone_deg > 0:
        plastic |= psi > (90.0 - slope) - axis_zone_deg
    return wa.run_from_arrays(np.stack([x, y], axis=1), stress, plastic, weight, slope, phi,
                              height=HEIGHT, unit_weight=GAMMA), k


# ---------------------------------------------------------------- k, root, wedge, tilt
@pytest.mark.parametrize("root", ["active", "passive"])
def test_fit_recovers_k_and_root(root):
    run, k = synthetic_run(root)
    region = wa.outer_wedge(run, (0.01, 0.05))
    fit = wa.fit_k(run, region)
    assert fit.matched_root == root
    np.testing.assert_allclose(fit.k_fe, k, rtol=1e-12, atol=0)
    assert fit.k_rel_error < 1e-12
    assert fit.residual_quantiles[-1] < 1e-10  # max pointwise residual of the linear form
    other = fit.rel_to_active if root == "passive" else fit.rel_to_passive
    assert other > 0.1


def test_fit_detects_a_wrong_field():
    """A field 5 % off the root in k_rr must not pass as the root."""
    run, k = synthetic_run("passive")
    run.s[:, 0] *= 1.05
    fit = wa.fit_k(run, wa.outer_wedge(run, (0.01, 0.05)))
    assert fit.matched_root == "passive"
    assert 0.03 < fit.k_rel_error < 0.06


@pytest.mark.parametrize("wedge_deg", [9.0, 15.0, 33.0])
def test_opening_angle_within_sector_resolution(wedge_deg):
    run, _ = synthetic_run("passive", wedge_deg=wedge_deg, axis_zone_deg=12.0)
    for window in [(0.005, 0.02), (0.01, 0.05), (0.2, 0.6)]:
        region = wa.outer_wedge(run, window, sector_width_deg=2.0)
        width = region.sector_edges_deg[1] - region.sector_edges_deg[0]
        assert region.exists
        assert abs(region.opening_angle_deg - wedge_deg) <= 0.5 * width + 1e-9  # true angle at a sector centre
        assert abs(region.axis_zone_deg - 12.0) <= 0.5 * width + 1e-9
        # the mask is exactly the window and the sectors below the opening angle
        m = region.mask(run)
        assert np.all(run.psi_s[m] < region.opening_angle_deg)
        assert np.all(run.depth_mask(window)[m])


def test_no_wedge_when_surface_is_elastic():
    run, _ = synthetic_run("passive", wedge_deg=0.0, axis_zone_deg=20.0)
    region = wa.outer_wedge(run, (0.01, 0.05))
    assert not region.exists
    assert region.opening_angle_deg == 0.0
    assert not region.mask(run).any()
    assert np.isnan(wa.fit_k(run, region).k_rel_error)


@pytest.mark.parametrize("root", ["active", "passive"])
def test_tilt_equals_yield_tilt(root):
    run, _ = synthetic_run(root)
    region = wa.outer_wedge(run, (0.01, 0.05))
    yd = wa.yield_directions(run, region, root)
    expected = yield_tilt_deg(SLOPE, PHI, root)
    assert yd.tilt_analytic_deg == pytest.approx(expected, abs=1e-12)
    assert yd.tilt_mean_deg == pytest.approx(expected, abs=1e-9)
    assert yd.tilt_std_deg < 1e-9
    assert (expected > 0) == (root == "passive")  # sign convention: passive tilts outward


def test_at_repose_double_root_and_vertical_lines():
    run, k = synthetic_run("active", slope=PHI, wedge_deg=20.0)
    fit = wa.fit_k(run, wa.outer_wedge(run, (0.01, 0.05)))
    assert fit.matched_root == "double"
    assert fit.k_rel_error < 1e-12
    yd = wa.yield_directions(run, wa.outer_wedge(run, (0.01, 0.05)), fit.matched_root)
    assert abs(yd.tilt_mean_deg) < 1e-9 and yd.tilt_analytic_deg == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------- self-similarity
def test_self_similar_field_is_self_similar_everywhere():
    run, _ = synthetic_run("passive", field="wedge")
    ss = wa.self_similarity(run)
    assert ss.resolved.all()
    assert ss.depth_range == [wa.DEFAULT_DEPTHS[0], wa.DEFAULT_DEPTHS[-1]]
    assert np.nanmax(ss.pairwise) < 1e-9
    assert np.nanmax(ss.drift_per_efold) < 1e-8


def test_z_squared_field_is_not_self_similar():
    run, _ = synthetic_run("passive", field="z2")
    ss = wa.self_similarity(run)
    assert ss.resolved.all()
    assert ss.depth_range is None
    # sigma/z = z g(S): the profile changes by one e-fold per e-fold of depth
    np.testing.assert_allclose(ss.drift_per_efold, 1.0, rtol=0.15)
    # and the norm is the stated one: D(z, z_ref) = |z / z_ref - 1| up to the band average
    expected = np.abs(ss.depths / ss.ref_depth - 1.0)
    np.testing.assert_allclose(ss.discrepancy, expected, rtol=0.05, atol=2e-3)


def test_self_similarity_range_ends_where_field_stops_scaling():
    run, _ = synthetic_run("passive", field="kinked")
    ss = wa.self_similarity(run, tol=0.01)
    assert ss.depth_range is not None
    assert ss.depth_range[0] == wa.DEFAULT_DEPTHS[0]
    # factor 1 + (z/H - 0.1): 1 % reached at z = 0.11 H; the bands reach 10 % further
    assert 0.08 < ss.depth_range[1] < 0.12


def test_outer_profile_restriction():
    """A field whose core (S/S0 < 0.5) drifts with depth while the outer part scales:
    the whole-profile test fails, the test restricted to S/S0 >= 0.5 passes."""
    run, _ = synthetic_run("passive", field="core")
    assert wa.self_similarity(run).depth_range is None
    outer = wa.self_similarity(run, s_min=0.5)
    assert outer.depth_range == [wa.DEFAULT_DEPTHS[0], wa.DEFAULT_DEPTHS[-1]]
    assert np.nanmax(outer.pairwise) < 1e-9


# ---------------------------------------------------------------- summary and files
REQUIRED_KEYS = {"exists", "opening_angle_deg", "self_similar_depth_range", "k_fe", "k_active",
                 "k_passive", "matched_root", "k_rel_error", "tilt_fe_deg", "tilt_analytic_deg"}


def write_run_folder(path, run):
    path.mkdir(parents=True, exist_ok=True)
    np.savez(path / "stress_qp.npz", x=run.x, stress=run.stress, plastic=run.plastic, weight=run.weight)
    params = {"geometry": {"slope_deg": run.slope_deg, "height": run.height},
              "material": {"friction_deg": run.friction_deg},
              "loading": {"unit_weight": run.unit_weight}}
    (path / "summary.json").write_text(json.dumps({"parameters": params}))


def test_summary_of_synthetic_folder(tmp_path):
    run, k = synthetic_run("passive", wedge_deg=15.0)
    write_run_folder(tmp_path / "syn", run)
    loaded = wa.load_run(tmp_path / "syn")
    assert (loaded.height, loaded.unit_weight, loaded.slope_deg) == (HEIGHT, GAMMA, SLOPE)
    res = wa.wedge_summary(tmp_path / "syn")
    assert REQUIRED_KEYS <= set(res)
    json.dumps(res, allow_nan=False)
    assert res["exists"] and abs(res["opening_angle_deg"] - 15.0) <= 2.0 + 1e-9
    assert res["matched_root"] == "passive" and res["k_rel_error"] < 1e-12
    np.testing.assert_allclose(res["k_fe"], k, rtol=1e-12)
    assert res["tilt_fe_deg"] == pytest.approx(yield_tilt_deg(SLOPE, PHI, "passive"), abs=1e-9)
    assert res["self_similar_depth_range"] == [wa.DEFAULT_DEPTHS[0], wa.DEFAULT_DEPTHS[-1]]


# ---------------------------------------------------------------- a real (coarse) FE run
COARSE = ["--set", "mesh.size=0.05", "--set", "mesh.apex_size=0.01", "--set", "mesh.surface_size=0.025"]


@pytest.fixture(scope="module")
def coarse_below_repose(tmp_path_factory):
    out = tmp_path_factory.mktemp("wedge") / "below"
    py = os.path.join(ROOT, ".venv", "bin", "python")
    py = py if os.path.exists(py) else sys.executable
    subprocess.run([py, "-m", "model", "run", "below-repose", "--out", str(out), *COARSE],
                   cwd=ROOT, check=True, capture_output=True, timeout=300)
    return out


def test_real_coarse_run(coarse_below_repose):
    res = wa.wedge_summary(coarse_below_repose)
    text = json.dumps(res, allow_nan=False)  # well-formed: no NaN/inf anywhere
    assert REQUIRED_KEYS <= set(res)
    # a plastic wedge attached to the free surface near the apex
    assert res["exists"] is True
    assert res["wedge_sectors"]["plastic_fraction"][0] > 0.5
    assert 0.0 < res["opening_angle_deg"] <= 90.0 - res["slope_deg"]
    assert res["matched_root"] in ("active", "passive")
    for key in ("k_fe", "k_active", "k_passive"):
        assert len(res[key]) == 3 and all(math.isfinite(v) for v in res[key])
    for key in ("k_rel_error", "tilt_fe_deg", "tilt_analytic_deg"):
        assert math.isfinite(res[key])
    assert len(res["by_depth"]) == len(wa.DEFAULT_DEPTH_WINDOWS) - 1
    assert "NaN" not in text and "Infinity" not in text
