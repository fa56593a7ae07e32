"""Spherical-harmonic synthesis of a main-field model (numba kernel, one core).

Potential (Schmidt semi-normalised, reference radius a = 6371.2 km):

    V = a Σ_n (a/r)^(n+1) Σ_m (g_nm cos mλ + h_nm sin mλ) P_n^m(cos θ)

and B = -∇V in spherical components, rotated from geocentric to geodetic NED as
WMM does (MAG_GeodeticToSpherical, MAG_RotateMagneticVector). The Legendre
recursion runs over Q_n^m = P_n^m / sin θ for m ≥ 1, so the east component
(which divides by sin θ) and dP/dθ stay finite at the geographic poles without
a separate pole branch.

Compilation is lazy (first call) and cached on disk (``cache=True``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

WGS84_A_KM = 6378.137
WGS84_F = 1.0 / 298.257223563
GEOMAG_REF_RADIUS_KM = 6371.2


def coef_index(n: int, m: int) -> int:
    """Flat index of (n, m) in the triangular coefficient layout, n ≥ m ≥ 0."""
    return n * (n + 1) // 2 + m


def n_coefs(nmax: int) -> int:
    """Number of (n, m) pairs for 0 ≤ m ≤ n ≤ nmax."""
    return coef_index(nmax, nmax) + 1


def recursion_tables(nmax: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Constants of the Schmidt semi-normalised recursion, in the flat (n, m) layout.

    P_n^m = ra·cosθ·P_{n-1}^m − rb·P_{n-2}^m with ra = (2n−1)/√(n²−m²),
    rb = √((n−1)²−m²)/√(n²−m²); sq = √(n²−m²) enters dP/dθ; sect[m] is the
    sectoral factor √((2m−1)/(2m)) of P_m^m = sect[m]·sinθ·P_{m−1}^{m−1}.
    """
    size = n_coefs(nmax)
    ra = np.zeros(size)
    rb = np.zeros(size)
    sq = np.zeros(size)
    for n in range(nmax + 1):
        for m in range(n + 1):
            k = coef_index(n, m)
            sq[k] = np.sqrt(n * n - m * m)
            if n > m:
                ra[k] = (2 * n - 1) / sq[k]
                rb[k] = np.sqrt(max((n - 1) ** 2 - m * m, 0)) / sq[k]
    sect = np.ones(nmax + 1)
    for m in range(2, nmax + 1):
        sect[m] = np.sqrt((2 * m - 1) / (2 * m))
    return ra, rb, sq, sect


@njit(cache=True)
def _pick(a, i):
    return a[i] if a.shape[0] > 1 else a[0]


@njit(cache=True)
def _point_xyz(lat_deg, lon_deg, hgt, g, h, nmax, ra, rb, sq, sect, rr):  # pragma: no cover - compiled
    """(Bx, By, Bz) in nT at one geodetic point for coefficients g, h up to degree nmax.

    rr is scratch of length ≥ nmax + 1 (filled with (a/r)^(n+2)).
    """
    e2 = WGS84_F * (2.0 - WGS84_F)
    deg = np.pi / 180.0
    phi = lat_deg * deg
    lam = lon_deg * deg
    sin_phi = np.sin(phi)
    cos_phi = np.cos(phi)
    # geodetic -> geocentric spherical (WMM MAG_GeodeticToSpherical)
    rc = WGS84_A_KM / np.sqrt(1.0 - e2 * sin_phi * sin_phi)
    xp = (rc + hgt) * cos_phi
    zp = (rc * (1.0 - e2) + hgt) * sin_phi
    r = np.sqrt(xp * xp + zp * zp)
    x = zp / r  # cos(colatitude) = sin(geocentric latitude)
    u = xp / r  # sin(colatitude) = cos(geocentric latitude)
    ar = GEOMAG_REF_RADIUS_KM / r
    rr[0] = ar * ar
    for n in range(1, nmax + 1):
        rr[n] = rr[n - 1] * ar  # (a/r)^(n+2)
    cos_l1 = np.cos(lam)
    sin_l1 = np.sin(lam)
    b_r = 0.0
    b_t = 0.0  # Σ rr·(g cos + h sin)·dP/dθ
    b_p = 0.0
    # m = 0: zonal terms of B_r (dP_n^0/dθ is taken in the m = 1 column)
    p2 = 0.0
    p1 = 1.0
    for n in range(1, nmax + 1):
        kk = n * (n + 1) // 2
        p = ra[kk] * x * p1 - rb[kk] * p2
        b_r += rr[n] * (n + 1) * g[kk] * p
        p2 = p1
        p1 = p
    cos_m = 1.0
    sin_m = 0.0
    q_mm = 1.0
    for m in range(1, nmax + 1):
        c = cos_m * cos_l1 - sin_m * sin_l1
        sin_m = sin_m * cos_l1 + cos_m * sin_l1
        cos_m = c
        if m > 1:
            q_mm *= sect[m] * u
        q2 = 0.0
        q1 = 0.0
        for n in range(m, nmax + 1):
            kk = n * (n + 1) // 2 + m
            if n == m:
                q = q_mm
            else:
                q = ra[kk] * x * q1 - rb[kk] * q2
            dp = n * x * q - sq[kk] * q1  # dP_n^m/dθ with Q = P/sinθ
            a_nm = g[kk] * cos_m + h[kk] * sin_m
            b_r += rr[n] * (n + 1) * a_nm * u * q
            b_t += rr[n] * a_nm * dp
            b_p += rr[n] * m * (g[kk] * sin_m - h[kk] * cos_m) * q
            if m == 1:
                # dP_n^0/dθ = −√(n(n+1)/2)·P_n^1
                b_t -= rr[n] * g[kk - 1] * np.sqrt(0.5 * n * (n + 1)) * u * q
            q2 = q1
            q1 = q
    # geocentric NED: X' = −B_θ = Σ(...)dP/dθ, Y' = B_λ, Z' = −B_r
    xs = b_t
    zs = -b_r
    # rotate by ψ = φ_c − φ (MAG_RotateMagneticVector)
    cos_psi = u * cos_phi + x * sin_phi
    sin_psi = x * cos_phi - u * sin_phi
    return xs * cos_psi - zs * sin_psi, b_p, xs * sin_psi + zs * cos_psi


@njit(cache=True)
def synth_xyz(lat, lon, alt_km, year, epochs, g_tab, h_tab, dg_tab, dh_tab, nmax_seg,
              ra, rb, sq, sect, out):  # pragma: no cover - compiled
    """Fill out[i] = (Bx, By, Bz) in nT for every point i.

    lat, lon (deg), alt_km, year are 1-D arrays of length N or 1 (broadcast).
    Coefficients at year t on segment k: g = g_tab[k] + (t − epochs[k])·dg_tab[k].
    """
    n_pts = out.shape[0]
    n_seg = epochs.shape[0]
    size = g_tab.shape[1]
    g = np.zeros(size)
    h = np.zeros(size)
    rr = np.zeros(sect.shape[0])
    prev_t = np.nan
    nmax = sect.shape[0] - 1
    for i in range(n_pts):
        t = _pick(year, i)
        if t != prev_t:
            k = 0
            while k + 1 < n_seg and t >= epochs[k + 1]:
                k += 1
            dt = t - epochs[k]
            for j in range(size):
                g[j] = g_tab[k, j] + dt * dg_tab[k, j]
                h[j] = h_tab[k, j] + dt * dh_tab[k, j]
            nmax = nmax_seg[k]
            prev_t = t
        out[i, 0], out[i, 1], out[i, 2] = _point_xyz(
            _pick(lat, i), _pick(lon, i), _pick(alt_km, i), g, h, nmax, ra, rb, sq, sect, rr
        )


@njit(cache=True)
def synth_xyz_static(lat, lon, alt_km, g, h, ra, rb, sq, sect, out):  # pragma: no cover - compiled
    """Fill out[i] = (Bx, By, Bz) in nT for fixed coefficients g, h (no time dependence).

    lat, lon (deg), alt_km are 1-D arrays of length N or 1 (broadcast); the degree is
    ``sect.shape[0] - 1`` (the tables of `recursion_tables`).
    """
    rr = np.zeros(sect.shape[0])
    nmax = sect.shape[0] - 1
    for i in range(out.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _point_xyz(
            _pick(lat, i), _pick(lon, i), _pick(alt_km, i), g, h, nmax, ra, rb, sq, sect, rr
        )
