"""model.analysis.apex_asymptotics: the departure exponents on synthetic fields of known form,
and the rates of convergence on sequences of known order."""
import math

import numpy as np
import pytest

from model.analysis import apex_asymptotics as aa
from model.analysis import wedge_analysis as wa


def _synthetic_run(f_zz, slope=20.0, plastic=None, n=60000, seed=1):
    """A pile of height 1 whose paper-frame stresses are s = z * f(z) (s_rr = s_zz =
    f_zz(z) z, s_rz = 0), written in the FE frame (tension positive) for run_from_arrays."""
    rng = np.random.default_rng(seed)
    t = math.tan(math.radians(slope))
    z = np.exp(rng.uniform(math.log(0.002), math.log(0.5), n))
    r = rng.uniform(0, 1, n) * z / t
    x, y = r, 1.0 - z
    s = f_zz(z) * z
    stress = np.column_stack([-s, -s, -0.3 * s, np.zeros(n)])  # tension positive
    pl = np.zeros(n, bool) if plastic is None else plastic(r, z)
    return wa.run_from_arrays(np.column_stack([x, y]), stress, pl, np.full(n, 1e-6), slope, 30.0)


def test_scaling_form_has_zero_departure():
    run = _synthetic_run(lambda z: np.full_like(z, 0.7))
    fit = aa.departure_exponents(aa.core_profile(run), "zz", (0.004, 0.1))
    assert abs(fit.n) < 1e-10
    assert abs(fit.relative_change) < 1e-10


@pytest.mark.parametrize("m", [-0.3, 0.5, 1.2])
def test_departure_exponent_of_a_power_law_correction(m):
    # f = f0 + b z^m: the increments go like z^m whatever f0 is
    run = _synthetic_run(lambda z: 0.7 + 0.05 * z**m)
    fit = aa.departure_exponents(aa.core_profile(run), "zz", (0.004, 0.1))
    assert fit.m == pytest.approx(m, abs=0.02)


def test_pure_power_exponent():
    run = _synthetic_run(lambda z: 0.7 * z**-0.15)
    fit = aa.departure_exponents(aa.core_profile(run), "zz", (0.004, 0.1))
    assert fit.n == pytest.approx(-0.15, abs=1e-3)


def test_plastic_bands_are_not_the_elastic_core():
    # plastic near the axis below z = 0.05: those bands are invalid, the deeper ones valid
    run = _synthetic_run(lambda z: np.full_like(z, 0.7), plastic=lambda r, z: z < 0.05)
    prof = aa.core_profile(run)
    assert not prof.valid[prof.depths < 0.04].any()
    assert prof.valid[(prof.depths > 0.07) & (prof.depths < 0.4)].all()


def test_observed_order_of_known_sequences():
    h = np.array([0.04, 0.02, 0.01])
    for p in (1.0, 2.0, 0.5):
        q = 3.0 + 0.7 * h**p
        assert aa.observed_order(h, q) == pytest.approx(p, rel=1e-6)
    # non-constant ratio
    h2 = np.array([0.03, 0.02, 0.005])
    assert aa.observed_order(h2, 1.0 - 2.0 * h2**1.5) == pytest.approx(1.5, rel=1e-6)
    # no monotone approach: no order
    assert math.isnan(aa.observed_order(h, [1.0, 0.5, 0.8]))


def test_order_to_limit():
    h = np.array([0.01, 0.005, 0.0025])
    np.testing.assert_allclose(aa.order_to_limit(h, 2 * h**2), [2.0, 2.0])
    assert np.all(aa.order_to_limit(h, [0.1, 0.2, 0.4]) < 0)  # growing error: negative order


def test_bad_input_is_refused():
    with pytest.raises(ValueError):
        aa.observed_order([0.1, 0.1, 0.05], [1, 2, 3])
    with pytest.raises(ValueError):
        aa.observed_order([0.1, 0.05], [1, 2])
    run = _synthetic_run(lambda z: np.full_like(z, 0.7), n=100)
    with pytest.raises(ValueError):
        aa.core_profile(run, s_max=0.0)
    with pytest.raises(ValueError):
        aa.departure_exponents(aa.core_profile(run), "xy")
