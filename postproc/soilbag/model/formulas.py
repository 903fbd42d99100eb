"""The paper's formulas (Predicting strength of soilbags under cyclic compression, §2)
as pure numpy functions.

Units: lengths in m, stresses in Pa, the bag tension T in N per metre of
thickness (2D), so T/H is a stress.  Compression positive (soil mechanics).
eps is the vertical strain of the bag, eps = 1 - H1/H0 (Fig. 2: the semicircles'
radius shrinks to r1 = (1 - eps) r0).  Every function accepts arrays.
"""
from __future__ import annotations

import numpy as np


# --- Eq. 1-4: stress of the wrapped soil ----------------------------------------

def soil_stress(sigma1, sigma3, T, B, H):
    """Eq. 4: (sigma_xx, sigma_yy) of the wrapped soil = (sigma3 + 2T/H, sigma1 + 2T/B).

    sigma1: vertical external stress (the plate stress), sigma3: horizontal
    external stress (0 in a uniaxial test), T: bag tension, B, H: current width
    and height of the bag."""
    sigma1, sigma3, T, B, H = map(np.asarray, (sigma1, sigma3, T, B, H))
    return sigma3 + 2 * T / H, sigma1 + 2 * T / B


# --- Eq. 5-7: Mohr-Coulomb with the bag's apparent cohesion ------------------------

def passive_coefficient(phi):
    """Kp = (1 + sin phi) / (1 - sin phi), phi in radians."""
    s = np.sin(phi)
    return (1 + s) / (1 - s)


def tension_cohesion(T, B, H, phi):
    """Eq. 7: apparent cohesion c_T = (T/H - T/B)/cos(phi) + (T/H + T/B) tan(phi)."""
    T, B, H = map(np.asarray, (T, B, H))
    return (T / H - T / B) / np.cos(phi) + (T / H + T / B) * np.tan(phi)


def strength(sigma3, c_s, c_T, phi):
    """Failure stress sigma1f = Kp sigma3 + 2 (c_s + c_T) sqrt(Kp) (Mohr-Coulomb with
    c = c_s + c_T); uniaxial compression: sigma3 = 0."""
    kp = passive_coefficient(phi)
    return kp * np.asarray(sigma3) + 2 * (np.asarray(c_s) + np.asarray(c_T)) * np.sqrt(kp)


def mohr_coulomb_margin(sigma_1s, sigma_3s, c_s, phi):
    """Eq. 5 as a residual: (s1 - s3)/2 - ((s1 + s3)/2 sin phi + c cos phi);
    zero on the failure line, negative inside it."""
    s1, s3 = np.asarray(sigma_1s), np.asarray(sigma_3s)
    return 0.5 * (s1 - s3) - (0.5 * (s1 + s3) * np.sin(phi) + c_s * np.cos(phi))


# --- Eq. 8-14: bag length under the constant-area assumption -----------------------

def perimeter0(r0, l0):
    """Eq. 8: L0 = 2 pi r0 + 2 l0."""
    return 2 * np.pi * np.asarray(r0) + 2 * np.asarray(l0)


def area0(r0, l0):
    """Eq. 9: S0 = pi r0^2 + 2 r0 l0."""
    r0, l0 = np.asarray(r0), np.asarray(l0)
    return np.pi * r0 ** 2 + 2 * r0 * l0


def perimeter1(eps, r0, l1):
    """Eq. 10: L1 = 2 pi (1 - eps) r0 + 2 l1."""
    return 2 * np.pi * (1 - np.asarray(eps)) * r0 + 2 * np.asarray(l1)


def area1(eps, r0, l1):
    """Eq. 11: S1 = pi (1 - eps)^2 r0^2 + 2 (1 - eps) r0 l1."""
    e = np.asarray(eps)
    return np.pi * (1 - e) ** 2 * r0 ** 2 + 2 * (1 - e) * r0 * np.asarray(l1)


def straight_length(eps, r0, l0):
    """Eq. 13 (from S1 = S0, Eq. 12): l1 = (pi r0 eps (2 - eps) + 2 l0) / (2 (1 - eps))."""
    e = np.asarray(eps, dtype=float)
    _check_strain(e)
    return (np.pi * r0 * e * (2 - e) + 2 * l0) / (2 * (1 - e))


def elongation(eps, r0, l0):
    """Eq. 14: Delta L = (pi eps^2 r0 + 2 eps l0) / (1 - eps) (constant area)."""
    e = np.asarray(eps, dtype=float)
    _check_strain(e)
    return (np.pi * e ** 2 * r0 + 2 * e * l0) / (1 - e)


def elongation_measured_area(eps, r0, l0, area):
    """Delta L from Eqs. 10-11 with the measured enclosed area S1 instead of S0:
    l1 = (S1 - pi (1-eps)^2 r0^2) / (2 (1-eps) r0), L1 = Eq. 10, Delta L = L1 - L0.
    With area = S0 it equals Eq. 14."""
    e = np.asarray(eps, dtype=float)
    _check_strain(e)
    l1 = (np.asarray(area) - np.pi * (1 - e) ** 2 * r0 ** 2) / (2 * (1 - e) * r0)
    return perimeter1(e, r0, l1) - perimeter0(r0, l0)


def _check_strain(e):
    if np.any(e >= 1) or np.any(e <= -1):
        raise ValueError("vertical strain must lie in (-1, 1): Eqs. 13-14 are singular at eps = 1")


# --- Eq. 15-16: tension and apparent cohesion against strain ------------------------

def chain_stiffness(bond_stiffness, n_bonds):
    """Bag stiffness k of Eq. 15 for n identical bonds in series around the bag:
    k = kbar_n Abar / n (N/m per metre of thickness)."""
    return np.asarray(bond_stiffness) / np.asarray(n_bonds)


def tension(eps, r0, l0, k):
    """Eq. 15 with Eq. 14: T = k Delta L."""
    return k * elongation(eps, r0, l0)


def tension_cohesion_strain(eps, r0, l0, k, B, H, phi):
    """Eq. 16: c_T(eps) = k Delta L(eps) [ (1/H - 1/B)/cos phi + (1/H + 1/B) tan phi ]."""
    return tension_cohesion(tension(eps, r0, l0, k), B, H, phi)


def shape_dimensions(eps, r0, l0):
    """Width and height of the bag's centreline under the paper's two assumptions
    (constant area, two semicircles and two straight sides): H1 = 2 (1 - eps) r0,
    B1 = 2 (1 - eps) r0 + l1 with l1 from Eq. 13."""
    e = np.asarray(eps, dtype=float)
    r1 = (1 - e) * r0
    return 2 * r1 + straight_length(e, r0, l0), 2 * r1
