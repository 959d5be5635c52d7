r"""Closed-form stresses in the outer plastic wedge of a 2D cohesionless pile.

Reference: O. Narayan & S. R. Nagel, *Incipient failure in sandpile models*
(``/work/shared/paper/narayan-nagel-incipient-failure-in-sandpile-models.tex``),
section 3 ("Elastoplastic models").

Paper frame and conventions (used everywhere in this module unless a function
says otherwise)
---------------------------------------------------------------------------
* ``r``: horizontal coordinate, measured outward from the pile axis (r >= 0 on
  the flank considered).
* ``z``: vertical coordinate measured DOWNWARD from the apex.
* Units with rho * g = 1.
* Stresses are COMPRESSION POSITIVE.  A paper-frame stress (or coefficient)
  triple is always stored in the order ``[s_rr, s_rz, s_zz]`` (last axis).
* ``theta`` (``slope_deg``) is the slope angle of the free surface from the
  horizontal; ``phi`` (``friction_deg``) the internal friction angle (= angle of
  repose of the paper).  The free surface of the right flank is
  ``z = r tan(theta)``; material occupies ``z > r tan(theta)``.

Force balance (gravity acts in +z; compression positive)::

    d_r s_rr + d_z s_rz = 0
    d_r s_rz + d_z s_zz = 1                                          (FB)

Mohr-Coulomb saturation (paper eq. M-C)::

    (s_rr - s_zz)^2 + 4 s_rz^2 = sin^2(phi) (s_rr + s_zz)^2          (MC)

Derivation of the wedge coefficients
------------------------------------
Under the scaling form the outermost plastic region has linear stresses
vanishing on the surface::

    s_ij = k_ij * u,      u = z - r tan(theta)   (u > 0 inside the pile)

so the surface z = r tan(theta) is traction free identically (every component
vanishes there).  With t = tan(theta), d_r u = -t and d_z u = 1, and (FB) gives::

    -t k_rr + k_rz = 0    =>   k_rz = t k_rr
    -t k_rz + k_zz = 1    =>   k_zz = 1 + t^2 k_rr

Write a = k_rr and c = 1 + t^2 = 1/cos^2(theta).  Then
``k_rr - k_zz = a(1 - t^2) - 1`` and ``k_rr + k_zz = a c + 1``, and (MC)
becomes, using (1 - t^2)^2 + 4 t^2 = c^2::

    a^2 c^2 - 2 a (1 - t^2) + 1 = sin^2(phi) (a c + 1)^2
    cos^2(phi) c^2 a^2 - 2 a [(1 - t^2) + sin^2(phi) c] + cos^2(phi) = 0.

Substituting a = cos^2(theta) q and multiplying by cos^4(theta)::

    cos^2(phi) q^2 - 2 q [cos(2 theta) + sin^2(phi)] + cos^2(phi) = 0.

Its discriminant/4 is
``(cos 2theta + sin^2 phi)^2 - cos^4 phi = (cos 2theta - cos 2phi)(1 + cos 2theta)
= 4 cos^2(theta) (cos^2 theta - cos^2 phi)``, non-negative iff theta <= phi
(no wedge solution exists for a slope steeper than the friction angle).  With
``D = sqrt(cos^2 theta - cos^2 phi) = sqrt(sin^2 phi - sin^2 theta)`` one has
``cos 2theta + sin^2 phi = cos^2 theta + D^2`` so the roots are perfect
squares::

    q_(-/+) = (cos(theta) -/+ D)^2 / cos^2(phi)

    k_rr = cos^2(theta) (cos(theta) -/+ D)^2 / cos^2(phi)
    k_rz = tan(theta) k_rr
    k_zz = 1 + tan^2(theta) k_rr

* ACTIVE root  (minus sign): the smaller horizontal stress k_rr, i.e. the lower
  lateral stress ratio K = k_rr / k_zz (material at the verge of failure by
  lateral extension).  At theta -> 0 it reduces to Rankine's
  K_a = (1 - sin phi)/(1 + sin phi).
* PASSIVE root (plus sign): the larger k_rr; at theta -> 0 it reduces to
  K_p = (1 + sin phi)/(1 - sin phi).

At theta = phi, D = 0 and the two roots coincide (double root)::

    k = [cos^2 phi, sin phi cos phi, 1 + sin^2 phi],

which satisfies the paper's relations
(s_zz - s_rr) = 2 s_rz tan(phi) = sin^2(phi) (s_zz + s_rr).

The field depends on (r, z) only through the depth below the surface, so it is
the classical Rankine infinite-slope state: on planes parallel to the surface
the obliquity (shear/normal) equals tan(theta).

Principal directions and slip lines
-----------------------------------
Directions (and lines) in the (r, z) plane are described by the angle ``beta``
from the DOWNWARD vertical, positive towards +r: the unit vector is
``(n_r, n_z) = (sin beta, cos beta)``.  A line with beta > 0 therefore has its
lower end further from the axis than its upper end ("tilts outward" in this
module's convention), dr/dz = tan(beta).  Lines are undirected, so angles are
reported modulo 180 deg in (-90, 90].  Examples: vertical line beta = 0; the
surface z = r tan(theta) has beta = 90 - theta.

The normal stress on direction beta is
``s_nn = p + ((s_zz - s_rr)/2) cos 2beta + s_rz sin 2beta`` with
p = (s_rr + s_zz)/2, so the MAJOR principal (compressive) direction is::

    alpha = 0.5 * atan2(2 s_rz, s_zz - s_rr)

and the principal values are p +/- R with R = sqrt(((s_rr - s_zz)/2)^2 + s_rz^2).

Slip (yield) lines: on a plane whose normal makes angle 45 + phi/2 with the
major direction, |tau|/sigma = tan(phi) when (MC) holds, i.e. the slip LINES
make angles +/-(45 - phi/2) with the major principal direction::

    beta_minus = alpha - (45 - phi/2)      beta_plus = alpha + (45 - phi/2).

Closed forms for the wedge (derived with the Mohr circle; the tests verify
them against the numerical route k -> principal axes -> slip lines).  Define
Delta in [0, 90] deg by ``sin(Delta) = sin(theta)/sin(phi)``.  The point of the
surface-parallel plane on the Mohr circle (obliquity theta) sits at central
angle ``psi`` with ``sin(psi - theta) = sin(Delta)``; active psi = theta + Delta,
passive psi = 180 + theta - Delta.  This gives::

    active :  alpha = (Delta - theta)/2
              beta_minus = (Delta - theta + phi)/2 - 45
                         = -[(90 - Delta) - (phi - theta)]/2   (<= 0)
              beta_plus  = 45 - (phi + theta - Delta)/2
    passive:  alpha = 90 - (Delta + theta)/2
              beta_minus = [(90 - Delta) + (phi - theta)]/2    (>= 0)
              beta_plus  = 135 - (Delta + theta + phi)/2   (mod 180)

At theta = phi (Delta = 90) both give alpha = 45 - phi/2, beta_minus = 0 (a
VERTICAL family) and beta_plus = 90 - phi = 90 - theta (the family PARALLEL to
the surface), as stated by the paper.  ``yield_tilt_deg`` returns beta_minus,
the family that is vertical at repose.  Below repose, with this module's sign
convention (positive = lower end further out), the PASSIVE root tilts outward
(beta_minus > 0) and the ACTIVE root tilts inward (beta_minus < 0, i.e. its
upper end leans outward).  Near repose both behave like
sqrt(phi - theta) because 90 - Delta does.

FE frame conversion
-------------------
See :func:`fe_to_paper` / :func:`paper_to_fe`: FE frame x horizontal (axis at
x = 0), y vertical UP (base y = 0, apex y = H), TENSION positive, stress vector
``[sxx, syy, szz, sxy]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "SlopeTooSteepError",
    "WedgeRoots",
    "PrincipalStresses",
    "SlipLineAngles",
    "SLOPE_TOLERANCE_DEG",
    "wedge_k",
    "wedge_stress",
    "principal_stresses",
    "slip_line_angles_deg",
    "yield_tilt_deg",
    "fe_to_paper",
    "paper_to_fe",
    "mohr_coulomb_ratio",
]

#: A slope exceeding the friction angle by at most this much (degrees) is
#: treated as being exactly at repose (round-off in a slope computed from mesh
#: geometry, e.g. atan(H / L)).
SLOPE_TOLERANCE_DEG = 1e-7


class SlopeTooSteepError(ValueError):
    """The slope angle exceeds the friction angle: no Mohr-Coulomb wedge exists."""


class WedgeRoots(NamedTuple):
    """The two wedge coefficient triples ``[k_rr, k_rz, k_zz]`` (compression positive).

    ``active``: smaller k_rr (lower lateral stress ratio k_rr/k_zz).
    ``passive``: larger k_rr.  They coincide at slope = friction angle.
    """

    active: np.ndarray
    passive: np.ndarray


class PrincipalStresses(NamedTuple):
    """Principal stresses of a paper-frame tensor (compression positive).

    ``major``/``minor``: the larger/smaller principal compression.
    ``major_angle_from_vertical_deg``: angle of the major principal direction
    from the downward vertical, positive towards +r (outward), in (-90, 90].
    """

    major: np.ndarray
    minor: np.ndarray
    major_angle_from_vertical_deg: np.ndarray


class SlipLineAngles(NamedTuple):
    """The two slip-line family directions, degrees from the downward vertical.

    Positive = the line's lower end is further from the axis (tilted outward).
    ``minus_deg`` = major direction rotated by -(45 - phi/2) (vertical at
    repose for the wedge); ``plus_deg`` = rotated by +(45 - phi/2) (parallel to
    the surface at repose).  Both reported in (-90, 90].
    """

    minus_deg: np.ndarray
    plus_deg: np.ndarray


def _check_angles(slope_deg: float, friction_deg: float) -> tuple[float, float]:
    slope = float(slope_deg)
    friction = float(friction_deg)
    if not (np.isfinite(slope) and np.isfinite(friction)):
        raise ValueError(f"angles must be finite, got slope={slope}, friction={friction}")
    if slope <= 0.0:
        raise ValueError(f"slope angle must be > 0 deg, got {slope}")
    if not (0.0 < friction < 90.0):
        raise ValueError(f"friction angle must be in (0, 90) deg, got {friction}")
    if slope > friction + SLOPE_TOLERANCE_DEG:
        raise SlopeTooSteepError(
            f"slope {slope} deg exceeds the friction angle {friction} deg: "
            "no Mohr-Coulomb wedge solution exists"
        )
    return min(slope, friction), friction


def wedge_k(slope_deg: float, friction_deg: float) -> WedgeRoots:
    r"""Coefficients k_ij of the outer plastic wedge, s_ij = k_ij (z - r tan theta).

    Closed form (see the module docstring for the derivation)::

        D    = sqrt(cos^2 theta - cos^2 phi)
        k_rr = cos^2 theta (cos theta -/+ D)^2 / cos^2 phi    (- active, + passive)
        k_rz = tan theta * k_rr
        k_zz = 1 + tan^2 theta * k_rr

    Compression positive, rho g = 1.  ``active`` has the smaller k_rr, i.e.
    the lower lateral stress ratio K = k_rr/k_zz; ``passive`` the larger.  At
    theta = phi (D = 0) both equal ``[cos^2 phi, sin phi cos phi, 1 + sin^2 phi]``.

    Parameters
    ----------
    slope_deg : slope angle theta from the horizontal, degrees, 0 < theta <= phi.
    friction_deg : friction angle phi, degrees, 0 < phi < 90.

    Raises
    ------
    SlopeTooSteepError
        theta > phi + SLOPE_TOLERANCE_DEG (negative discriminant).  A slope
        within the tolerance above phi is treated as theta = phi.
    ValueError
        theta <= 0, phi <= 0 or phi >= 90, or non-finite input.
    """
    slope, friction = _check_angles(slope_deg, friction_deg)
    theta = np.deg2rad(slope)
    phi = np.deg2rad(friction)
    cos_t, cos_p = np.cos(theta), np.cos(phi)
    # discriminant/(4 cos^2 theta); may be ~ -eps at theta == phi from round-off
    disc = cos_t**2 - cos_p**2
    disc_sqrt = np.sqrt(max(disc, 0.0))
    tan_t = np.tan(theta)

    def triple(k_rr: float) -> np.ndarray:
        return np.array([k_rr, tan_t * k_rr, 1.0 + tan_t**2 * k_rr])

    k_rr_active = cos_t**2 * (cos_t - disc_sqrt) ** 2 / cos_p**2
    k_rr_passive = cos_t**2 * (cos_t + disc_sqrt) ** 2 / cos_p**2
    return WedgeRoots(active=triple(k_rr_active), passive=triple(k_rr_passive))


def wedge_stress(k, r, z, slope_deg: float) -> np.ndarray:
    """Linear wedge stress field s_ij = k_ij (z - r tan theta), paper frame.

    Parameters
    ----------
    k : array (3,) ``[k_rr, k_rz, k_zz]`` (e.g. a field of :func:`wedge_k`).
    r, z : arrays (broadcastable) of paper coordinates (r outward, z down from apex).
    slope_deg : slope angle theta in degrees.

    Returns
    -------
    array (..., 3) ``[s_rr, s_rz, s_zz]``, compression positive.  The linear
    field is returned everywhere, including above the surface (where it is
    negative); no clipping is done.
    """
    k = np.asarray(k, dtype=float)
    if k.shape != (3,):
        raise ValueError(f"k must have shape (3,), got {k.shape}")
    depth_below_surface = np.asarray(z, dtype=float) - np.asarray(r, dtype=float) * np.tan(
        np.deg2rad(float(slope_deg))
    )
    return depth_below_surface[..., None] * k


def _components(s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    s = np.asarray(s, dtype=float)
    if s.shape[-1] != 3:
        raise ValueError(f"paper-frame stress must have last dimension 3 [s_rr, s_rz, s_zz], got {s.shape}")
    return s[..., 0], s[..., 1], s[..., 2]


def principal_stresses(s) -> PrincipalStresses:
    """Principal stresses and major direction of paper-frame tensor(s).

    Parameters
    ----------
    s : array (..., 3) ``[s_rr, s_rz, s_zz]`` compression positive (a stress
        or a wedge coefficient triple k; for s = k u with u > 0 the directions
        are those of k and the values scale with u).

    Returns
    -------
    PrincipalStresses(major, minor, major_angle_from_vertical_deg)::

        p = (s_rr + s_zz)/2,  R = sqrt(((s_rr - s_zz)/2)^2 + s_rz^2)
        major = p + R,  minor = p - R
        alpha = 0.5 atan2(2 s_rz, s_zz - s_rr)   [deg]

    alpha is the angle of the major (most compressive) principal direction from
    the DOWNWARD vertical, positive towards +r (outward), unit vector
    (sin alpha, cos alpha) in (r, z); range (-90, 90].  For an isotropic
    tensor (R = 0) the direction is undefined and 0 is returned.
    """
    s_rr, s_rz, s_zz = _components(s)
    mean = 0.5 * (s_rr + s_zz)
    radius = np.hypot(0.5 * (s_rr - s_zz), s_rz)
    alpha_deg = 0.5 * np.rad2deg(np.arctan2(2.0 * s_rz, s_zz - s_rr))
    alpha_deg = np.where(alpha_deg <= -90.0, alpha_deg + 180.0, alpha_deg)
    return PrincipalStresses(major=mean + radius, minor=mean - radius, major_angle_from_vertical_deg=alpha_deg)


def _wrap_line_angle_deg(angle_deg):
    """Map an undirected line angle to (-90, 90]."""
    wrapped = np.mod(np.asarray(angle_deg, dtype=float) + 90.0, 180.0) - 90.0  # [-90, 90)
    return np.where(wrapped == -90.0, 90.0, wrapped)


def slip_line_angles_deg(s, friction_deg: float) -> SlipLineAngles:
    """Directions of the two slip-line (yield-line) families, degrees from the vertical.

    The slip lines make angles +/-(45 - phi/2) with the major principal
    compressive direction alpha (see :func:`principal_stresses`)::

        minus_deg = alpha - (45 - phi/2),   plus_deg = alpha + (45 - phi/2)

    Angles are measured from the DOWNWARD vertical, positive towards +r, i.e.
    positive = the line's lower end is further from the axis than its upper end
    (tilted outward); reported in (-90, 90].  For the wedge (s_rz > 0,
    alpha in (0, 90)) ``minus_deg`` is the family that is vertical at theta = phi
    and ``plus_deg`` the family parallel to the surface there.

    Only meaningful where (MC) is saturated (use :func:`mohr_coulomb_ratio`);
    elsewhere these are the lines of maximum obliquity only if phi is replaced
    by the mobilised friction angle.
    """
    friction = float(friction_deg)
    if not (0.0 < friction < 90.0):
        raise ValueError(f"friction angle must be in (0, 90) deg, got {friction}")
    alpha = principal_stresses(s).major_angle_from_vertical_deg
    half_gap = 45.0 - 0.5 * friction
    return SlipLineAngles(
        minus_deg=_wrap_line_angle_deg(alpha - half_gap),
        plus_deg=_wrap_line_angle_deg(alpha + half_gap),
    )


def yield_tilt_deg(slope_deg: float, friction_deg: float, root: str = "active") -> float:
    """Tilt from the vertical of the slip-line family that is vertical at repose.

    Computed as ``slip_line_angles_deg(wedge_k(...)[root], phi).minus_deg``.
    Sign convention: POSITIVE = the line tilts outward, i.e. its lower end is
    further from the pile axis than its upper end (dr/dz = tan(tilt) > 0 in
    the paper frame, z downward).

    Closed form, with sin(Delta) = sin(theta)/sin(phi), Delta in [0, 90]::

        active : tilt = -[(90 - Delta) - (phi - theta)]/2   (<= 0, inward)
        passive: tilt = +[(90 - Delta) + (phi - theta)]/2   (>= 0, outward)

    Both vanish at theta = phi.  As theta -> 0 the active tilt -> -(45 - phi/2)
    and the passive tilt -> 45 + phi/2.

    Parameters
    ----------
    root : 'active' or 'passive' (see :func:`wedge_k`).
    """
    roots = wedge_k(slope_deg, friction_deg)
    if root == "active":
        k = roots.active
    elif root == "passive":
        k = roots.passive
    else:
        raise ValueError(f"root must be 'active' or 'passive', got {root!r}")
    return float(slip_line_angles_deg(k, friction_deg).minus_deg)


def fe_to_paper(x, y, stress_fe, height: float):
    r"""Convert FE-frame points and stresses to the paper frame.

    FE frame: x horizontal (pile axis at x = 0), y vertical UP (base y = 0,
    apex y = H = ``height``), TENSION positive, stress vector
    ``[sxx, syy, szz, sxy]`` (last axis, length 4; szz, the out-of-plane
    component, is dropped).

    Paper frame: r = |x| outward from the axis, z = H - y downward from the
    apex, COMPRESSION positive, ``[s_rr, s_rz, s_zz]``.

    Derivation.  Compression-positive tensor sigma_p = -sigma_t.  With unit
    vectors e_r = side * e_x (side = +1 for x >= 0, -1 for x < 0) and
    e_z = -e_y::

        s_rr = e_r . sigma_p . e_r = -sxx          (side^2 = 1)
        s_zz = e_z . sigma_p . e_z = -syy          ((-1)^2 = 1)
        s_rz = e_r . sigma_p . e_z = side * (-1) * (-1) * sxy = side * sxy

    So on the right flank s_rz = +sxy and on the left flank s_rz = -sxy: the
    mirror x -> -x reverses e_r, and a reflection flips the sign of the shear
    component while leaving the normal components unchanged.  This makes a
    mirror-symmetric FE solution (sxy odd in x) map onto one and the same
    paper-frame field from both flanks, so both flanks can be compared with
    the same wedge theory (whose free surface is z = r tan theta).  Points on
    the axis (x = 0) are treated as right-flank points.  Force balance is
    preserved: d_x sxx + d_y sxy = 0 and d_x sxy + d_y syy = rho g (FE, tension
    positive, gravity -y) map onto (FB) on either flank.

    Returns
    -------
    r, z : arrays shaped like broadcast(x, y)
    s_paper : array (..., 3) ``[s_rr, s_rz, s_zz]`` compression positive.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    stress_fe = np.asarray(stress_fe, dtype=float)
    if stress_fe.shape[-1] != 4:
        raise ValueError(f"stress_fe must have last dimension 4 [sxx, syy, szz, sxy], got {stress_fe.shape}")
    side = np.where(x < 0.0, -1.0, 1.0)
    r = side * x
    z = float(height) - y
    sxx, syy, sxy = stress_fe[..., 0], stress_fe[..., 1], stress_fe[..., 3]
    s_paper = np.stack([-sxx, side * sxy, -syy], axis=-1)
    return r, z, s_paper


def paper_to_fe(r, z, s_paper, height: float, side=1.0, szz=np.nan):
    """Inverse of :func:`fe_to_paper` for the in-plane components.

    x = side * r, y = H - z, sxx = -s_rr, syy = -s_zz, sxy = side * s_rz
    (tension positive), with ``side`` = +1 (right flank, x >= 0) or -1 (left
    flank), scalar or broadcastable array.  The paper theory says nothing about
    the out-of-plane stress, so the returned szz is the ``szz`` argument
    (default NaN, so that it cannot be used by accident).

    Returns
    -------
    x, y : arrays
    stress_fe : array (..., 4) ``[sxx, syy, szz, sxy]`` tension positive.
    """
    side = np.asarray(side, dtype=float)
    if not np.all(np.abs(side) == 1.0):
        raise ValueError("side must be +1 (right flank) or -1 (left flank)")
    r = np.asarray(r, dtype=float)
    z = np.asarray(z, dtype=float)
    s_rr, s_rz, s_zz = _components(s_paper)
    x = side * r
    y = float(height) - z
    sxy = side * s_rz
    szz_arr = np.broadcast_to(np.asarray(szz, dtype=float), np.shape(s_rr))
    stress_fe = np.stack(np.broadcast_arrays(-s_rr, -s_zz, szz_arr, sxy), axis=-1)
    return x, y, stress_fe


def mohr_coulomb_ratio(s, friction_deg: float | None = None) -> np.ndarray:
    """Mobilised Mohr-Coulomb ratio of paper-frame stress(es).

    Returns::

        m = sqrt((s_rr - s_zz)^2 + 4 s_rz^2) / (s_rr + s_zz) = R / p
          = (major - minor)/(major + minor) = sin(phi_mobilised)

    (compression positive).  If ``friction_deg`` is given, m / sin(phi) is
    returned instead, so that 1 means the (MC) criterion is saturated (at
    yield) and > 1 means it is violated.  This is the square root of the
    paper's LHS/RHS ratio, so it is linear in the distance to the cone.

    Frame invariant (R and p are invariants), so it can also be applied to
    FE stresses after :func:`fe_to_paper`.  Mean stress p <= 0 (tensile or
    zero, which a cohesionless material cannot carry with R > 0) gives +inf;
    a stress-free point (R = p = 0) gives NaN.
    """
    s_rr, s_rz, s_zz = _components(s)
    radius2 = np.hypot(s_rr - s_zz, 2.0 * s_rz)  # = 2R
    mean2 = s_rr + s_zz  # = 2p
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(mean2 > 0.0, radius2 / np.where(mean2 > 0.0, mean2, 1.0), np.inf)
    ratio = np.where((mean2 <= 0.0) & (radius2 == 0.0) & (mean2 == 0.0), np.nan, ratio)
    if friction_deg is not None:
        friction = float(friction_deg)
        if not (0.0 < friction < 90.0):
            raise ValueError(f"friction angle must be in (0, 90) deg, got {friction}")
        ratio = ratio / np.sin(np.deg2rad(friction))
    return ratio
