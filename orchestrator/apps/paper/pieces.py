"""The pure pieces of ``pcosim paper``: closed forms and FE analyses the figures are made of."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import scipy.sparse.linalg as spla
from tqdm import tqdm

import catenary_model as cm
from catenary_model.fe import dominant_wavelength, span_stiffness

from .reference import FIT_RANGES_HZ

__all__ = ["string_deflection", "fe_point_deflection", "wavelength_sweep", "fit_ranges", "height_spectrum",
           "largest_harmonics", "asm2_fit"]


def string_deflection(x, x0: float, F: float, k: float, T: float) -> np.ndarray:
    """Static deflection [m] of a tensioned string on an elastic foundation under a point
    force F at x0: w = F / (2 sqrt(k T)) exp(-sqrt(k/T) |x - x0|) (ASM2 at v = 0, Omega = 0;
    its value under the load is F / k_z, Eq. 31)."""
    x = np.asarray(x, dtype=float)
    return F / (2.0 * math.sqrt(k * T)) * np.exp(-math.sqrt(k / T) * np.abs(x - x0))


def fe_point_deflection(model, x_loads, F: float) -> np.ndarray:
    """Static contact-wire deflection [m] at every contact-wire node for a point force F [N]
    at each contact-wire node x_loads: K u = f (all droppers in tension, as in Fig. 8);
    shape (len(x_loads), n_nodes), 0 at the anchors."""
    xc = model.x_contact
    idx = [int(np.argmin(np.abs(xc - x0))) for x0 in np.atleast_1d(x_loads)]
    rhs = np.zeros((model.n_dof, len(idx)))
    for j, i in enumerate(idx):
        d = model.contact_dof[i]
        if d < 0:
            raise cm.ParameterError(f"fe_point_deflection: x = {xc[i]:g} m is an anchor (a fixed node)")
        rhs[d, j] = F
    u = spla.splu(model.K.tocsc()).solve(rhs)
    dof = model.contact_dof
    return np.where(dof[None, :] >= 0, u[np.maximum(dof, 0), :].T, 0.0)


def wavelength_sweep(model, f_hz, progress: bool = True) -> np.ndarray:
    """Dominant wavelength [m] of the FE response to a unit harmonic force at mid-span of the
    middle span (v = 0) at each frequency f_hz [Hz] (Eqs. 37-40, Fig. 11)."""
    f_hz = np.asarray(f_hz, dtype=float)
    out = np.empty(f_hz.size)
    for j, f in enumerate(tqdm(f_hz, desc="wavelength sweep", unit="freq", disable=not progress,
                               leave=False)):
        out[j] = dominant_wavelength(model, 2 * np.pi * f)[0]
    return out


def fit_ranges(f_hz, lam, params, ranges=FIT_RANGES_HZ) -> dict:
    """Least-squares mu [kg/m] of ASM2's lambda_Omega (Eq. 36) to the FE wavelengths over each
    frequency range (Table 1): {name: {"mu": ..., "rms_m": ..., "n": ...}}."""
    f_hz, lam = np.asarray(f_hz, dtype=float), np.asarray(lam, dtype=float)
    out = {}
    for name, (lo, hi) in ranges.items():
        sel = (f_hz >= lo - 1e-9) & (f_hz <= hi + 1e-9)
        mu, rms = cm.fit_density(2 * np.pi * f_hz[sel], lam[sel], params)
        out[name] = {"mu_kg_per_m": mu, "rms_m": rms, "n_frequencies": int(sel.sum())}
    return out


def height_spectrum(profile: cm.HeightProfile, n_max: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Harmonic numbers 1..n_max and amplitudes |Z_n| [m] of the span-periodic height (Eq. 26,
    Fig. 13)."""
    n, _, Z = profile.harmonics(n_max)
    return n, np.abs(Z)


def largest_harmonics(n: np.ndarray, amp: np.ndarray, count: int = 2) -> list[int]:
    """The ``count`` harmonic numbers of largest amplitude, largest first."""
    return [int(v) for v in n[np.argsort(amp)[::-1][:count]]]


def asm2_fit(model, progress: bool = True) -> dict:
    """ASM2's k and mu fitted to the FE model exactly as the static part does: k from the mean
    k_z over the middle span (Eqs. 31-32), mu by least squares on the FE wavelengths 10-40 Hz
    every 1 Hz (Table 1)."""
    T = model.design.contact_wire.T
    kz_mean = span_stiffness(model)[3]
    k = cm.support_stiffness_from_vertical_stiffness(kz_mean, T)
    lo, hi = FIT_RANGES_HZ["10-40"]
    f_hz = np.arange(lo, hi + 1e-9, 1.0)
    lam = wavelength_sweep(model, f_hz, progress)
    fit = fit_ranges(f_hz, lam, replace(cm.SEED_ASM2, k=k), {"10-40": (lo, hi)})["10-40"]
    return {"kz_mean_N_per_m": kz_mean, "k_N_per_m2": k, "mu_kg_per_m": fit["mu_kg_per_m"]}
