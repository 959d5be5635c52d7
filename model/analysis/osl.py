r"""Constitutive-equation (OSL) side of Narayan & Nagel, *Incipient failure in sandpile models*.

Reference: ``/work/shared/paper/narayan-nagel-incipient-failure-in-sandpile-models.tex``,
section 2 ("Constitutive equation models"), which builds on the oriented-stress-linearity
(OSL) closure of Bouchaud, Cates & Claudin (1995) and Wittmer, Cates & Claudin (1996/97).

Frame and conventions (the same as :mod:`model.analysis.wedge_theory`)
--------------------------------------------------------------
* ``r`` horizontal, ``z`` DOWNWARD from the apex, rho g = 1, COMPRESSION POSITIVE, stress
  triples ordered ``[s_rr, s_rz, s_zz]`` (last axis).
* The pile is at its angle of repose: free surfaces ``z = |r| tan(phi)``, material at
  ``z >= |r| tan(phi)``.  ``phi`` is given in DEGREES (``phi_deg``) everywhere.
* Functions about one flank (``eta_of_mu``, the pulses, the MC check) use the right flank
  r > 0.  :func:`osl_stress` and :func:`base_pressure` take a SIGNED ``r`` (the Cartesian
  x of a frame with the axis at 0): there ``s_rz`` is the Cartesian shear (compression
  positive), ODD in r, while ``s_rr``/``s_zz`` are even.  On the left flank this signed
  shear is minus the shear of wedge_theory's flank frame (``fe_to_paper``: r = |x|, s_rz
  flipped on x < 0), so both frames describe the same field.

Force balance (gravity along +z)::

    d_r s_rr + d_z s_rz = 0,      d_r s_rz + d_z s_zz = 1.                        (FB)

Mohr-Coulomb (paper eq. M-C), written as F(s) <= 0 with::

    F(s) = (s_rr - s_zz)^2 + 4 s_rz^2 - sin^2(phi) (s_rr + s_zz)^2.               (MC)

1. The one-parameter family
---------------------------
Closure (paper eq. consrel, right flank; the mirror image r -> -r flips the sign of the
odd component s_rz, so on the left flank it reads s_rr = eta s_zz - mu s_rz)::

    s_rr = eta s_zz + mu s_rz.                                                  (OSL)

*Outer state.*  In the outer region both characteristics through a point run up to the
free surface, so the stress there depends only on the depth below the surface,
``s = k u`` with ``u = z - r tan(phi)``.  (FB) gives ``k_rz = t k_rr`` and
``k_zz = 1 + t^2 k_rr`` (t = tan phi), i.e. the Rankine infinite-slope state whose
surface-parallel planes carry obliquity tan(phi): at repose the Mohr circle must touch
the friction line at that point, which leaves the single (double-root) state::

    k = [cos^2 phi, sin phi cos phi, 1 + sin^2 phi]            (= wedge_k(phi, phi))

Indeed s_zz - s_rr = 2 sin^2 phi u = 2 s_rz tan phi = sin^2 phi (s_zz + s_rr) (paper's
relation, since s_zz + s_rr = 2u), and F = 4 sin^4 + 4 sin^2 cos^2 - 4 sin^2 = 0.

*eta(mu).*  Imposing (OSL) on k: cos^2 = eta (1 + sin^2) + mu sin cos, so::

    eta(mu) = cos(phi) [cos(phi) - mu sin(phi)] / (1 + sin^2 phi),
    mu(eta) = [cos^2 phi - eta (1 + sin^2 phi)] / (sin phi cos phi).

Conversely, for a closure obeying this relation, the depth-only solution of (FB) +
(OSL), ``k_rr = eta / (1 - eta t^2 - mu t)``, is exactly cos^2 phi, i.e. the outer
region of every member is on the verge of failure.

*Characteristics.*  With s_zz = -d_r V, s_rz = d_z V (solves the second (FB) for the
perturbation) and (OSL), the first (FB) becomes (paper eq. waveeqn)
``-eta V_rr + mu V_rz + V_zz = 0``.  A wave V = G(r - c z) gives
``(c^2 - mu c - eta) G'' = 0``, so the characteristic slopes dr/dz = c solve::

    c^2 - mu c - eta = 0,       c_{1,2} = [mu +/- sqrt(mu^2 + 4 eta)] / 2,
    c1 + c2 = mu,               c1 c2 = -eta.

The discriminant mu^2 + 4 eta(mu) is a quadratic in mu with negative discriminant
(-16 cos^2 phi / (1 + sin^2 phi)^2), so every member is hyperbolic.  The paper's
relation ``eta/c1 + mu = c1`` is the characteristic equation divided by c1, valid for all
mu; equivalently eta / c1 = -c2 = |c2|.  With P(c) = c^2 - mu c - eta one finds
P(cot phi) = eta / sin^2 phi, and since P(0) = -eta::

    c1 tan(phi) < 1   <=>   eta > 0   <=>   mu < cot(phi)   <=>   c2 < 0 < c1.

The inner region |r| < c1 z and the outer region c1 z < r < z cot(phi) both exist
exactly for mu < cot(phi) (paper: "c1 tan phi < 1 in order for the existence of an outer
region").  The family can be labelled by c1 in (sin cos / (1 + sin^2), cot phi) instead
of mu in (-inf, cot phi): eliminating eta = -c1 c2 and mu = c1 + c2 from the eta(mu)
relation gives ``c2 = cos (cos - c1 sin) / (sin cos - c1 (1 + sin^2))`` (see
:func:`member_from_c1`).  At mu = cot(phi): eta = 0, c2 = 0, c1 = cot phi (characteristic
along the free surface, no outer region); for mu > cot(phi): eta < 0, 0 < c2 < c1 and
c1 tan(phi) > 1, again no outer region -- the outward characteristic from the apex leaves
the pile, the construction below does not apply (:func:`osl_stress` refuses such mu).

2. The inner region (Wittmer, Cates & Claudin solution at repose)
------------------------------------------------------------------
Right half of the inner region 0 <= r < c1 z: take s linear in (r, z).  (FB) with
s = a r + b z gives a_rr = 0 and a_rz + b_zz = 1; mirror symmetry (s_rz odd) together
with continuity of the traction on the axis plane r = 0 forces s_rz(0, z) = 0 (b_rz = 0).
Hence::

    s_rr = B z,     s_rz = C r,     s_zz = (1 - C) z + D r.

(OSL) then gives B = eta (1 - C) and D = -mu C / eta.  Matching on r = c1 z (normal
n = (1, -c1)): the traction s.n must be continuous.  The admissible jumps of (OSL)
fields across a c1 characteristic are [s] = alpha m (x) m with m = (c1, 1) along the line
(m (x) m has zero traction on the line, and obeys (OSL) because c1^2 = eta + mu c1), so
the two traction equations have rank one on (OSL) fields and fix the single unknown C.
With k_rr - c1 k_rz = cos (cos - c1 sin) and 1 - c1 t = (cos - c1 sin)/cos, the r
component of the traction reads ``eta (1 - C) - c1^2 C = (cos - c1 sin)^2``, i.e.::

    C = [eta - (cos - c1 sin)^2] / (eta + c1^2)  =  sin phi cos phi / c1 - sin^2 phi,

the second form after substituting c2(c1) above (both numerators and denominators carry
the factor Q = c1^2 + (cos - c1 sin)^2).  Then s_rz is continuous across r = c1 z
(inner C c1 z = outer sin cos (1 - c1 t) z), so alpha = 0: the WHOLE stress tensor is
continuous across the boundary (no force chain from the apex), only its gradient
jumps.  Collected (right half, 0 <= r <= c1 z, phi in the trigonometric functions)::

    C     = sin cos / c1 - sin^2                 (0 < C < 1 for mu < cot phi)
    s_rz  = C r
    s_zz  = (1 - C) z + D r,     D = -mu C / eta = C (1/c1 + 1/c2)
    s_rr  = eta (1 - C) z        (independent of r)

and the mirror image for r < 0 (s_zz, s_rr even, s_rz odd; D |r| is the kink on the axis
for mu != 0).

*Base pressure and the central dip.*  p(r) = s_zz(r, H): inner ``(1 - C) H + D |r|``,
outer ``(1 + sin^2)(H - |r| tan phi)``, zero beyond |r| = H cot phi.  Since C > 0 and
eta > 0 for every member with an outer region, the slope D at the axis has the sign of
-mu: a DIP (strict local minimum at r = 0) <=> mu < 0 <=> c1 < |c2| <=> eta >
cos^2 phi / (1 + sin^2 phi); mu = 0 gives a flat top, 0 < mu < cot phi a central peak
(cusp).  The fixed-principal-axes (FPA) model -- major axis fixed at the outer state's
45 - phi/2 from the vertical, i.e. s_zz - s_rr = 2 cot(90 - phi) s_rz -- is the member
eta = 1, mu = -2 tan phi (c1 = tan(45 - phi/2), c2 = -1/c1): it has a dip, as is known.

*MC admissibility of the inner region.*  On a horizontal line the inner stress is
linear in r, its end at r = c1 z lies on the MC cone (continuity with the outer state) and
the MC set is a convex cone, so the inner region obeys MC iff the axis state
[eta (1 - C), 0, 1 - C] z does: K_a <= eta <= K_p with K_a,p = (1 -/+ sin)/(1 +/- sin),
i.e.::

    mu_p = -2 (1 + sin) / ((1 - sin) cos)  <=  mu  <=  mu_a = 2 (1 - sin) / ((1 + sin) cos).

Members with an outer region but mu outside [mu_p, mu_a] have an inner region that itself
violates MC near the axis (see :func:`mc_admissible_mu_range`).

3. The localized outward force
------------------------------
A body force f e_r at (r0, z0) in the outer region: the change s' obeys (FB) with source
f delta(r - r0) delta(z - z0) in the r equation, zero in the z equation, (OSL), and zero
traction change on the free surface.  With xi_i = (r - r0) - c_i (z - z0)::

    L V := -eta V_rr + mu V_rz + V_zz = f delta delta,
    V   = lambda Theta(-xi1) Theta(xi2),     lambda = f / (c1 - c2) = f / (c1 + |c2|),

i.e. V = lambda inside the downward cone between the two characteristics below the
source and 0 elsewhere (so nothing reaches the free surface above).  Below the source this
equals the paper's eq. (Vsoln); but note that eq. (Vsoln) read literally for ALL z is a
sum of two functions of one characteristic variable each, hence satisfies L V = 0
everywhere and carries no force (its lines also continue above the source and hit the
free surface).  The paper's expressions must be read with a factor Theta(z - z0)
(:func:`perturbation_potential` offers both forms so the tests can show this).  The force
check: for V = F(xi1) G(xi2), L V = -(c1 - c2)^2 F' G', and d xi1 d xi2 = (c1 - c2) dr dz,
so the integral of L V is lambda (c1 - c2) = f.  Stresses (paper eq. stress, z > z0)::

    s'_zz = -V_r = lambda [delta(xi1) - delta(xi2)],
    s'_rz =  V_z = lambda [c1 delta(xi1) + |c2| delta(xi2)],
    s'_rr = eta s'_zz + mu s'_rz.

The outward pulse (along r - r0 = c1 (z - z0), z > z0) is ``lambda delta(xi1) m (x) m``
with m = (c1, 1), amplitudes ``[s'_rr, s'_rz, s'_zz] = lambda [c1^2, c1, 1]`` (the paper's
s'_zz = s'_zr / c1 and s'_rr = c1 s'_zr, using eta + mu c1 = c1^2): a compressive force
chain along the characteristic.  The inward pulse (along r - r0 = -|c2| (z - z0)) is
``-lambda delta(xi2) m2 (x) m2``, m2 = (c2, 1): a TENSILE chain.  The horizontal transport
across a line z = const > z0 is the integral of s'_rz dr = lambda (c1 + |c2|) = f and the
vertical one is lambda (1 - 1) = 0.  (The inward pulse is reflected at the axis; this
module does not model that, and nothing here needs it.)

*Linearised MC.*  F is quadratic, F(s0 + eps A) = F(s0) + eps dF + eps^2 F(A), with
F(s0) = 0 in the outer region and::

    dF = 2 (s_rr - s_zz)(A_rr - A_zz) + 8 s_rz A_rz - 2 sin^2 (s_rr + s_zz)(A_rr + A_zz).

(Dividing dF <= 0 by 2 (s_rr + s_zz)(A_rr + A_zz) > 0 gives the paper's eq. yield1.) On the
outer state, s_zz - s_rr = 2 sin^2 u, s_rz = sin cos u, s_rr + s_zz = 2u, this reduces to
``dF = 8 u sin cos (A_rz - tan(phi) A_rr)`` and, for the outward pulse, to
``8 u sin cos lambda c1 (1 - c1 tan phi)`` -- the paper's [1 - c1 tan phi] s'_zr.
:func:`mohr_coulomb_violated_by_outward_force` does NOT use this reduction: it evaluates
dF from the generic formula on the actual stresses (wedge_theory's outer state plus the
pulse amplitudes) and cross-checks it with a central finite difference in eps, so the
tests compare the paper's algebra with the numbers.  For f > 0 and every member with an
outer region (c1 tan phi < 1) the change is positive: MC is violated.  (The inward
pulse gives dF = 8 u sin cos lambda (|c2| + c2^2 tan phi) > 0 as well, for every member;
an inward force f < 0 gives dF < 0 on both pulses.)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from model.analysis.wedge_theory import wedge_k, wedge_stress

__all__ = [
    "NoOuterRegionError",
    "OSLMember",
    "InnerSolution",
    "PulseAmplitudes",
    "MCCheck",
    "outer_k",
    "outer_stress",
    "eta_of_mu",
    "mu_of_eta",
    "characteristic_speeds",
    "osl_member",
    "member_from_c1",
    "fpa_mu",
    "mc_admissible_mu_range",
    "inner_solution",
    "osl_stress",
    "base_pressure",
    "has_central_dip",
    "mohr_coulomb_function",
    "mohr_coulomb_first_order_change",
    "pulse_amplitudes",
    "perturbation_potential",
    "perturbation_stress",
    "outward_pulse_mc_check",
    "mohr_coulomb_violated_by_outward_force",
    "violation_table",
]


class NoOuterRegionError(ValueError):
    """The member has c1 tan(phi) >= 1 (mu >= cot phi): the pile has no outer region."""


class OSLMember(NamedTuple):
    """One member of the family: closure s_rr = eta s_zz + mu s_rz (right flank).

    ``c1`` > ``c2`` are the characteristic slopes dr/dz (c1 > 0 > c2 iff
    ``has_outer_region``, i.e. c1 tan phi < 1, eta > 0, mu < cot phi).
    """

    phi_deg: float
    mu: float
    eta: float
    c1: float
    c2: float
    c1_tan_phi: float
    has_outer_region: bool


class InnerSolution(NamedTuple):
    """Inner-region coefficients (right half 0 <= r <= c1 z)::

    s_rr = B z,   s_rz = C r,   s_zz = (1 - C) z + D r.
    """

    B: float
    C: float
    D: float


class PulseAmplitudes(NamedTuple):
    """Coefficients ``[s'_rr, s'_rz, s'_zz]`` of the delta pulses of the point-force response.

    ``outward`` multiplies delta(xi1) (line r - r0 = c1 (z - z0), z > z0);
    ``inward`` multiplies delta(xi2) (line r - r0 = c2 (z - z0), z > z0).
    ``lam`` = f / (c1 - c2).
    """

    lam: float
    outward: np.ndarray
    inward: np.ndarray


class MCCheck(NamedTuple):
    """First-order change of F = (s_rr - s_zz)^2 + 4 s_rz^2 - sin^2 phi (s_rr + s_zz)^2.

    Evaluated at ``point`` = (r, z) on the outward pulse, with the unperturbed outer
    stress ``s0`` and the pulse amplitude tensor ``amplitude`` (coefficient of delta).
    ``dF_exact`` = gradient of F at s0 contracted with the amplitude;
    ``dF_central`` = [F(s0 + eps A) - F(s0 - eps A)] / (2 eps) (exact for a quadratic, up
    to round-off); ``F_plus_minus_F0`` = F(s0 + eps A) - F(s0) (includes the eps^2 term);
    ``F0`` = F(s0) (zero up to round-off); ``paper_reduced`` = the paper's
    8 u sin cos [1 - c1 tan phi] s'_zr, for comparison only.
    """

    point: tuple[float, float]
    s0: np.ndarray
    amplitude: np.ndarray
    eps: float
    F0: float
    dF_exact: float
    dF_central: float
    F_plus_minus_F0: float
    paper_reduced: float
    violated: bool


# ---------------------------------------------------------------------------- helpers


def _phi_rad(phi_deg: float) -> float:
    phi = float(phi_deg)
    if not (np.isfinite(phi) and 0.0 < phi < 90.0):
        raise ValueError(f"angle of repose phi must be in (0, 90) deg, got {phi_deg}")
    return np.deg2rad(phi)


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    return value


def _require_outer(member: OSLMember) -> None:
    if not member.has_outer_region:
        raise NoOuterRegionError(
            f"mu = {member.mu} >= cot(phi) = {1.0 / np.tan(np.deg2rad(member.phi_deg))}: "
            f"c1 tan(phi) = {member.c1_tan_phi} >= 1, the pile has no outer region "
            "(the outward characteristic from the apex leaves the pile)"
        )


# ------------------------------------------------------------------- 1. the family


def outer_k(phi_deg: float) -> np.ndarray:
    """Outer-state coefficients k = [cos^2 phi, sin phi cos phi, 1 + sin^2 phi].

    Taken from :func:`model.analysis.wedge_theory.wedge_k` at slope = friction = phi (the double
    root, where the active and passive roots coincide); s = k (z - r tan phi).
    """
    _phi_rad(phi_deg)
    return wedge_k(phi_deg, phi_deg).active.copy()


def outer_stress(r, z, phi_deg: float) -> np.ndarray:
    """Outer (Coulomb, at-failure) stress at SIGNED r: s_rr, s_zz even, s_rz odd in r.

    ``k (z - |r| tan phi)`` with the s_rz component multiplied by sign(r) (sign(0) = +1),
    via :func:`model.analysis.wedge_theory.wedge_stress`.  Returned everywhere (no masking).
    """
    r = np.asarray(r, dtype=float)
    side = np.where(r < 0.0, -1.0, 1.0)
    s = wedge_stress(outer_k(phi_deg), np.abs(r), z, phi_deg)
    s[..., 1] = s[..., 1] * side
    return s


def eta_of_mu(mu: float, phi_deg: float) -> float:
    """eta(mu) = cos phi (cos phi - mu sin phi) / (1 + sin^2 phi).

    The closure s_rr = eta s_zz + mu s_rz imposed on the outer state k (see module
    docstring).  Decreasing in mu; eta > 0 <=> mu < cot phi.
    """
    phi = _phi_rad(phi_deg)
    mu = _finite("mu", mu)
    s, c = np.sin(phi), np.cos(phi)
    return float(c * (c - mu * s) / (1.0 + s * s))


def mu_of_eta(eta: float, phi_deg: float) -> float:
    """Inverse of :func:`eta_of_mu`: mu = [cos^2 phi - eta (1 + sin^2 phi)] / (sin phi cos phi)."""
    phi = _phi_rad(phi_deg)
    eta = _finite("eta", eta)
    s, c = np.sin(phi), np.cos(phi)
    return float((c * c - eta * (1.0 + s * s)) / (s * c))


def characteristic_speeds(mu: float, eta: float) -> tuple[float, float]:
    """Roots c1 >= c2 of c^2 - mu c - eta = 0 (characteristic slopes dr/dz).

    c_{1,2} = [mu +/- sqrt(mu^2 + 4 eta)] / 2.  Raises ValueError if mu^2 + 4 eta < 0
    (elliptic; never the case on the eta(mu) family).  c2 is computed as -eta / c1 when
    that is the numerically stable form.
    """
    mu = _finite("mu", mu)
    eta = _finite("eta", eta)
    disc = mu * mu + 4.0 * eta
    if disc < 0.0:
        raise ValueError(f"mu^2 + 4 eta = {disc} < 0: elliptic, no real characteristics")
    root = np.sqrt(disc)
    if mu >= 0.0:
        c1 = 0.5 * (mu + root)
        c2 = -eta / c1 if c1 != 0.0 else 0.0
    else:
        c2 = 0.5 * (mu - root)
        c1 = -eta / c2
    return float(c1), float(c2)


def osl_member(mu: float, phi_deg: float) -> OSLMember:
    """The family member with parameter mu at angle of repose phi (degrees)."""
    phi = _phi_rad(phi_deg)
    mu = _finite("mu", mu)
    eta = eta_of_mu(mu, phi_deg)
    c1, c2 = characteristic_speeds(mu, eta)
    c1_tan = c1 * np.tan(phi)
    return OSLMember(
        phi_deg=float(phi_deg),
        mu=mu,
        eta=eta,
        c1=c1,
        c2=c2,
        c1_tan_phi=float(c1_tan),
        has_outer_region=bool(eta > 0.0 and c1_tan < 1.0),
    )


def member_from_c1(c1: float, phi_deg: float) -> OSLMember:
    """Member labelled by its outward speed c1 in (sin cos / (1 + sin^2), cot phi).

    c2 = cos (cos - c1 sin) / (sin cos - c1 (1 + sin^2)), mu = c1 + c2 (module docstring).
    """
    phi = _phi_rad(phi_deg)
    c1 = _finite("c1", c1)
    s, c = np.sin(phi), np.cos(phi)
    denom = s * c - c1 * (1.0 + s * s)
    if denom == 0.0:
        raise ValueError("c1 = sin cos / (1 + sin^2) corresponds to mu -> -infinity")
    c2 = c * (c - c1 * s) / denom
    return osl_member(c1 + c2, phi_deg)


def fpa_mu(phi_deg: float) -> float:
    """mu of the fixed-principal-axes member: -2 tan(phi) (then eta = 1).

    FPA: the major axis is fixed at the outer state's angle alpha = 45 - phi/2 from the
    vertical (bisecting the vertical and the free surface), i.e.
    s_zz - s_rr = 2 s_rz cot(2 alpha) = 2 s_rz tan(phi), s_rr = s_zz - 2 tan(phi) s_rz.
    """
    return float(-2.0 * np.tan(_phi_rad(phi_deg)))


def mc_admissible_mu_range(phi_deg: float) -> tuple[float, float]:
    """[mu_p, mu_a]: members whose INNER region also obeys Mohr-Coulomb.

    The axis state has s_rr/s_zz = eta; the inner region obeys MC iff
    K_a <= eta <= K_p (module docstring), i.e.
    mu_p = -2 (1 + sin) / ((1 - sin) cos) <= mu <= mu_a = 2 (1 - sin) / ((1 + sin) cos).
    Every mu < cot(phi) has an outer region; mu_a < cot(phi).
    """
    phi = _phi_rad(phi_deg)
    s, c = np.sin(phi), np.cos(phi)
    return float(-2.0 * (1.0 + s) / ((1.0 - s) * c)), float(2.0 * (1.0 - s) / ((1.0 + s) * c))


# ----------------------------------------------------------------- 2. inner region


def inner_solution(mu: float, phi_deg: float) -> InnerSolution:
    """Inner-region coefficients B, C, D (module docstring, section 2).

    C = sin cos / c1 - sin^2,  B = eta (1 - C),  D = -mu C / eta = C (1/c1 + 1/c2).
    Raises NoOuterRegionError for mu >= cot phi.
    """
    member = osl_member(mu, phi_deg)
    _require_outer(member)
    phi = np.deg2rad(float(phi_deg))
    s, c = np.sin(phi), np.cos(phi)
    C = s * c / member.c1 - s * s
    return InnerSolution(B=member.eta * (1.0 - C), C=C, D=-member.mu * C / member.eta)


def osl_stress(r, z, mu: float, phi_deg: float) -> np.ndarray:
    """Stress of the whole pile at repose for family member mu; SIGNED r.

    Returns array (..., 3) ``[s_rr, s_rz, s_zz]`` (compression positive, rho g = 1):
    inner region |r| <= c1 z: ``[B z, C r, (1 - C) z + D |r|]``; outer region
    c1 z < |r| <= z cot phi: the Coulomb state ``k (z - |r| tan phi)`` with s_rz odd in r.
    Outside the pile (z < |r| tan phi or z < 0) NaN.  s_rz is the Cartesian shear (odd);
    the left flank obeys s_rr = eta s_zz - mu s_rz.
    Raises NoOuterRegionError for mu >= cot phi.
    """
    member = osl_member(mu, phi_deg)
    _require_outer(member)
    inner = inner_solution(mu, phi_deg)
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    r, z = np.broadcast_arrays(r, z)
    ar = np.abs(r)
    s_in = np.stack([inner.B * z, inner.C * r, (1.0 - inner.C) * z + inner.D * ar], axis=-1)
    s_out = outer_stress(r, z, phi_deg)
    is_inner = ar <= member.c1 * z
    out = np.where(is_inner[..., None], s_in, s_out)
    inside = (z >= 0.0) & (z >= ar * np.tan(np.deg2rad(float(phi_deg))) * (1.0 - 1e-12))
    return np.where(inside[..., None], out, np.nan)


def base_pressure(r, mu: float, phi_deg: float, height: float) -> np.ndarray:
    """Vertical pressure s_zz on the base z = H at signed r; 0 outside the pile.

    Inner |r| <= c1 H: (1 - C) H + D |r|; outer: (1 + sin^2 phi)(H - |r| tan phi).
    """
    height = _finite("height", height)
    if height <= 0.0:
        raise ValueError(f"height must be > 0, got {height}")
    r = np.asarray(r, dtype=float)
    s = osl_stress(r, np.full_like(r, height), mu, phi_deg)
    return np.where(np.isnan(s[..., 2]), 0.0, s[..., 2])


def has_central_dip(mu: float, phi_deg: float) -> bool:
    """True iff the base pressure has a strict local minimum at r = 0 (D > 0 <=> mu < 0)."""
    return bool(inner_solution(mu, phi_deg).D > 0.0)


# ------------------------------------------------------------- 3. the perturbation


def mohr_coulomb_function(s, phi_deg: float) -> np.ndarray:
    """F(s) = (s_rr - s_zz)^2 + 4 s_rz^2 - sin^2 phi (s_rr + s_zz)^2 (F <= 0: MC obeyed)."""
    phi = _phi_rad(phi_deg)
    s = np.asarray(s, dtype=float)
    s_rr, s_rz, s_zz = s[..., 0], s[..., 1], s[..., 2]
    return (s_rr - s_zz) ** 2 + 4.0 * s_rz**2 - np.sin(phi) ** 2 * (s_rr + s_zz) ** 2


def mohr_coulomb_first_order_change(s0, ds, phi_deg: float) -> np.ndarray:
    """dF = d/d eps F(s0 + eps ds) at eps = 0 (generic, any s0 and ds).

    dF = 2 (s_rr - s_zz)(ds_rr - ds_zz) + 8 s_rz ds_rz - 2 sin^2 phi (s_rr + s_zz)(ds_rr + ds_zz).
    """
    phi = _phi_rad(phi_deg)
    s0 = np.asarray(s0, dtype=float)
    ds = np.asarray(ds, dtype=float)
    return (
        2.0 * (s0[..., 0] - s0[..., 2]) * (ds[..., 0] - ds[..., 2])
        + 8.0 * s0[..., 1] * ds[..., 1]
        - 2.0 * np.sin(phi) ** 2 * (s0[..., 0] + s0[..., 2]) * (ds[..., 0] + ds[..., 2])
    )


def pulse_amplitudes(mu: float, phi_deg: float, f: float) -> PulseAmplitudes:
    """Delta-pulse coefficients of the point-force response (module docstring, section 3).

    lambda = f / (c1 - c2); outward: [eta + mu c1, c1, 1] lambda (= lambda [c1^2, c1, 1]);
    inward: [-eta + mu |c2|, |c2|, -1] lambda (= -lambda [c2^2, c2, 1]).  s'_rr is built from
    the closure, not from the simplified forms, so the tests can check the simplification.
    Raises NoOuterRegionError for mu >= cot phi.
    """
    member = osl_member(mu, phi_deg)
    _require_outer(member)
    f = _finite("f", f)
    lam = f / (member.c1 - member.c2)
    eta, c1, c2 = member.eta, member.c1, member.c2

    def amp(s_zz, s_rz):
        return np.array([eta * s_zz + mu * s_rz, s_rz, s_zz])

    return PulseAmplitudes(lam=lam, outward=amp(lam, lam * c1), inward=amp(-lam, lam * abs(c2)))


def _smooth_step(x, width):
    """Logistic step Theta_w(x) = 1 / (1 + exp(-x / w)) and its derivative."""
    x = np.asarray(x, dtype=float) / width
    step = 0.5 * (1.0 + np.tanh(0.5 * x))
    return step, step * (1.0 - step) / width


def perturbation_potential(r, z, mu, phi_deg, r0, z0, f, width, form="causal"):
    """Regularised Airy-type potential V of the response, and its first derivatives.

    ``form='causal'``: V = lambda Theta_w(-xi1) Theta_w(xi2), the solution used here (V =
    lambda in the downward cone of the source, 0 above); L V is a smooth bump of integral f
    at the source.  ``form='paper_literal'``: the paper's eq. (Vsoln) for all z,
    V = lambda [Theta_w(-xi1) - Theta_w(-xi2)], for which L V = 0 identically.
    Theta_w is a logistic step of width ``width`` (-> Theta as width -> 0).

    Returns (V, V_r, V_z), arrays shaped like broadcast(r, z).
    """
    member = osl_member(mu, phi_deg)
    _require_outer(member)
    width = _finite("width", width)
    if width <= 0.0:
        raise ValueError("width must be > 0")
    lam = _finite("f", f) / (member.c1 - member.c2)
    c1, c2 = member.c1, member.c2
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    xi1 = (r - r0) - c1 * (z - z0)
    xi2 = (r - r0) - c2 * (z - z0)
    a, da = _smooth_step(-xi1, width)  # Theta(-xi1); d/dxi1 = -da
    if form == "causal":
        b, db = _smooth_step(xi2, width)  # Theta(xi2); d/dxi2 = +db
        V = lam * a * b
        V_r = lam * (-da * b + a * db)
        V_z = lam * (c1 * da * b - c2 * a * db)
    elif form == "paper_literal":
        b, db = _smooth_step(-xi2, width)  # Theta(-xi2); d/dxi2 = -db
        V = lam * (a - b)
        V_r = lam * (-da + db)
        V_z = lam * (c1 * da - c2 * db)
    else:
        raise ValueError(f"form must be 'causal' or 'paper_literal', got {form!r}")
    return V, V_r, V_z


def perturbation_stress(r, z, mu, phi_deg, r0, z0, f, width, form="causal") -> np.ndarray:
    """Regularised stress change s' = [eta s'_zz + mu s'_rz, V_z, -V_r] (right flank).

    From :func:`perturbation_potential`; with width -> 0 the causal form tends to the
    paper's eq. (stress) for z > z0 and 0 for z < z0.  The reflection of the inward pulse at
    the axis is not included: valid for r > 0 above the depth z0 + r0/|c2| where the
    inward pulse reaches the axis.
    """
    member = osl_member(mu, phi_deg)
    _, V_r, V_z = perturbation_potential(r, z, mu, phi_deg, r0, z0, f, width, form=form)
    s_zz = -V_r
    s_rz = V_z
    return np.stack([member.eta * s_zz + member.mu * s_rz, s_rz, s_zz], axis=-1)


def _check_outer_point(member: OSLMember, r0: float, z0: float) -> None:
    t = np.tan(np.deg2rad(member.phi_deg))
    if not (z0 > 0.0 and member.c1 * z0 < r0 < z0 / t):
        raise ValueError(
            f"(r0, z0) = ({r0}, {z0}) is not in the outer region c1 z0 < r0 < z0 cot phi "
            f"(c1 = {member.c1}, cot phi = {1.0 / t})"
        )


def outward_pulse_mc_check(
    mu: float,
    phi_deg: float,
    r0: float,
    z0: float,
    f: float,
    depth_below_source: float | None = None,
    rel_eps: float = 1e-6,
    formal: bool = False,
) -> MCCheck:
    """First-order change of F on the outward pulse of a force f e_r at (r0, z0).

    The point is (r0 + c1 d, z0 + d) with d = ``depth_below_source`` (default 0.5 z0); it
    stays in the outer region (r - c1 z = r0 - c1 z0 > 0) and below the free surface.
    s0 is wedge_theory's outer state there; A = ``pulse_amplitudes(...).outward``.  dF is
    computed from the generic formula and by a central difference with
    eps = rel_eps |s0| / |A|.  ``violated`` <=> dF_exact > 1e-12 |s0| |A| (and the central
    difference agrees in sign, else RuntimeError).

    ``formal=True`` (for members WITHOUT an outer region only): evaluate the same algebra
    on the Coulomb state at a point of the flank (r0 < z0 cot phi), which is not a state
    the member produces; used to show the sign flips at c1 tan phi = 1.
    """
    member = osl_member(mu, phi_deg)
    r0 = _finite("r0", r0)
    z0 = _finite("z0", z0)
    f = _finite("f", f)
    c1, c2 = member.c1, member.c2
    t = np.tan(np.deg2rad(float(phi_deg)))
    if formal:
        if member.has_outer_region:
            raise ValueError("formal=True is only for members without an outer region")
        if not (z0 > 0.0 and 0.0 < r0 < z0 / t):
            raise ValueError("(r0, z0) must be on the flank: 0 < r0 < z0 cot phi")
        lam = f / (c1 - c2)
        amplitude = lam * np.array([member.eta + member.mu * c1, c1, 1.0])
    else:
        _require_outer(member)
        _check_outer_point(member, r0, z0)
        amplitude = pulse_amplitudes(mu, phi_deg, f).outward
    d = 0.5 * z0 if depth_below_source is None else _finite("depth_below_source", depth_below_source)
    if d <= 0.0:
        raise ValueError("depth_below_source must be > 0 (the pulse runs below the source)")
    r, z = r0 + c1 * d, z0 + d
    if formal:  # keep the point on the flank for the formal evaluation
        r = r0
        z = z0
    s0 = wedge_stress(outer_k(phi_deg), r, z, phi_deg)
    scale_s = float(np.linalg.norm(s0))
    scale_a = float(np.linalg.norm(amplitude))
    F0 = float(mohr_coulomb_function(s0, phi_deg))
    if scale_a == 0.0:
        return MCCheck((r, z), s0, amplitude, 0.0, F0, 0.0, 0.0, 0.0, 0.0, False)
    eps = rel_eps * scale_s / scale_a
    dF = float(mohr_coulomb_first_order_change(s0, amplitude, phi_deg))
    F_plus = float(mohr_coulomb_function(s0 + eps * amplitude, phi_deg))
    F_minus = float(mohr_coulomb_function(s0 - eps * amplitude, phi_deg))
    dF_central = (F_plus - F_minus) / (2.0 * eps)
    phi = np.deg2rad(float(phi_deg))
    u = z - r * t
    paper = 8.0 * u * np.sin(phi) * np.cos(phi) * (1.0 - c1 * t) * amplitude[1]
    tol = 1e-12 * scale_s * scale_a
    if abs(dF) > 1e3 * tol and np.sign(dF) != np.sign(dF_central):
        raise RuntimeError(f"exact and finite-difference first-order changes disagree: {dF} vs {dF_central}")
    return MCCheck(
        point=(float(r), float(z)),
        s0=s0,
        amplitude=amplitude,
        eps=float(eps),
        F0=F0,
        dF_exact=dF,
        dF_central=float(dF_central),
        F_plus_minus_F0=float(F_plus - F0),
        paper_reduced=float(paper),
        violated=bool(dF > tol),
    )


def mohr_coulomb_violated_by_outward_force(mu: float, phi_deg: float, r0: float, z0: float, f: float) -> bool:
    """Does a horizontal force f (f > 0 outward) at (r0, z0) in the outer region violate MC?

    Decided from the first-order change of F on the outward pulse, computed directly
    from the stresses (:func:`outward_pulse_mc_check`), not from the paper's reduced form.
    Raises NoOuterRegionError (mu >= cot phi) or ValueError ((r0, z0) not in the outer
    region c1 z0 < r0 < z0 cot phi).
    """
    return outward_pulse_mc_check(mu, phi_deg, r0, z0, f).violated


# ------------------------------------------------------------ 4. violation table


def violation_table(
    phi_deg: float,
    mus=None,
    depths=(0.25, 0.5, 1.0),
    fractions=(0.02, 0.25, 0.5, 0.75, 0.98),
    f: float = 1.0,
) -> dict[str, np.ndarray]:
    """Table (dict of equal-length 1-D arrays, one row per (mu, position)) of the MC check.

    ``mus`` default: 43 values -- 37 members with an outer region spanning
    mu in [3 mu_p, 0.9999 cot phi] (20 of them in [mu_p, mu_a], endpoints included, plus 0
    and FPA = -2 tan phi) and 6 members with mu > cot phi (no outer region).
    Positions: z0 in ``depths`` (pile heights are irrelevant -- everything scales), and
    r0 = z0 [c1 + s (cot phi - c1)] for s in ``fractions`` (inside the outer region).
    For members without an outer region the rows are FORMAL: r0 = s z0 cot phi on the
    flank, Coulomb state, ``has_outer_region`` False, ``violated`` False by definition
    (nothing to violate -- the region does not exist), and the formal sign in
    ``formal_violation``.

    Columns: mu, eta, c1, c2, c1_tan_phi, has_outer_region, mc_admissible_inner, r0, z0,
    fraction, dF_exact, dF_central, paper_reduced, violated, formal_violation.
    """
    phi = _phi_rad(phi_deg)
    cot = 1.0 / np.tan(phi)
    mu_p, mu_a = mc_admissible_mu_range(phi_deg)
    if mus is None:
        wide = np.linspace(3.0 * mu_p, mu_p, 8, endpoint=False)
        core = np.linspace(mu_p, mu_a, 20)
        upper = mu_a + (cot - mu_a) * np.array([0.2, 0.4, 0.6, 0.8, 0.9, 0.99, 0.9999])
        beyond = cot * np.array([1.0001, 1.01, 1.1, 1.5, 2.0, 4.0])
        mus = np.concatenate([wide, core, upper, [0.0, fpa_mu(phi_deg)], beyond])
    mus = np.unique(np.asarray(mus, dtype=float))
    cols: dict[str, list] = {k: [] for k in (
        "mu", "eta", "c1", "c2", "c1_tan_phi", "has_outer_region", "mc_admissible_inner",
        "r0", "z0", "fraction", "dF_exact", "dF_central", "paper_reduced", "violated",
        "formal_violation")}
    for mu in mus:
        m = osl_member(mu, phi_deg)
        for z0 in depths:
            for frac in fractions:
                if m.has_outer_region:
                    r0 = z0 * (m.c1 + frac * (cot - m.c1))
                    chk = outward_pulse_mc_check(mu, phi_deg, r0, z0, f)
                    violated = chk.violated
                else:
                    r0 = frac * z0 * cot
                    chk = outward_pulse_mc_check(mu, phi_deg, r0, z0, f, formal=True)
                    violated = False
                row = dict(
                    mu=m.mu, eta=m.eta, c1=m.c1, c2=m.c2, c1_tan_phi=m.c1_tan_phi,
                    has_outer_region=m.has_outer_region,
                    mc_admissible_inner=bool(mu_p <= mu <= mu_a),
                    r0=r0, z0=z0, fraction=frac, dF_exact=chk.dF_exact,
                    dF_central=chk.dF_central, paper_reduced=chk.paper_reduced,
                    violated=violated, formal_violation=chk.dF_exact > 0.0,
                )
                for k, v in row.items():
                    cols[k].append(v)
    return {k: np.asarray(v) for k, v in cols.items()}
