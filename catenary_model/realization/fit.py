"""Rational fits of the ASM2 moving-frame receptances, for their time-domain realisation.

Each receptance the contact points need (H11 = H22, and for two pantographs H12(L), H21(L),
Eqs. 15-17) is approximated as

    H(Omega) ~ exp(-i Omega tau) * R(i Omega),    R(s) = sum_j r_j / (s - a_j)   (strictly proper)

with R fitted by vector fitting (:mod:`catenary_model.realization.vectfit`) on a dense
frequency grid that resolves the sharp moving-frame resonance near
sqrt(k/mu) sqrt(1 - v^2/v_c^2), and ``tau`` a transport delay chosen for the waves that travel
between the pantographs. The fit is checked on a second, denser grid from 0.5 to 20 Hz.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import zipfile
from dataclasses import astuple, dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from pcosim_base import ParameterError, require_in_range, require_nonnegative

from ..analytic.parameters import ASM2Parameters, critical_speed
from ..analytic.receptance import receptances
from .vectfit import RationalModel, vector_fit

__all__ = ["ReceptanceFit", "fit_receptance", "clear_fit_cache", "use_fit_store", "resonance_frequency_hz",
           "FIT_TOLERANCE_RANGE"]

#: The target errors a fit may be asked for: below 1e-6 no fit of up to 40 pole pairs gets
#: closer (the best one is returned anyway), above 10 % the receptance would be another one.
FIT_TOLERANCE_RANGE = (1e-6, 0.1)

_FLOOR = 1e-2  # errors are relative to max(|H|, _FLOOR |H11|): couplings below 1 % of H11 count absolutely
_MIN_DELAY = 0.02  # [s] a delay is 0 or at least this (>= 2 communication steps up to 10 ms)
_CHECK_BAND_HZ = (0.5, 20.0)


def resonance_frequency_hz(params: ASM2Parameters, v: float) -> float | None:
    """The moving-frame resonance sqrt(k/mu) sqrt(1 - v^2/v_c^2) / 2 pi [Hz], None above v_c."""
    r = 1.0 - (v / critical_speed(params)) ** 2
    return float(np.sqrt(params.k / params.mu * r) / (2 * np.pi)) if r > 0 else None


def _fit_grid(params: ASM2Parameters, v: float) -> np.ndarray:
    parts = [np.arange(0.01, 25.0, 0.02), np.geomspace(25.0, 100.0, 60)[1:]]
    fcr = resonance_frequency_hz(params, v)
    if fcr is not None:
        parts.append(fcr + np.linspace(-0.06, 0.06, 241))
    f = np.unique(np.concatenate(parts))
    return f[f > 0]


def _check_grid(params: ASM2Parameters, v: float) -> np.ndarray:
    lo, hi = _CHECK_BAND_HZ
    parts = [np.linspace(lo, hi, 3901) + 0.0013]
    fcr = resonance_frequency_hz(params, v)
    if fcr is not None:
        parts.append(fcr + np.linspace(-0.05, 0.05, 401) + 0.00013)
    f = np.unique(np.concatenate(parts))
    return f[(f >= lo) & (f <= hi)]


def _closed_form(params, v, L, which, f):
    h11, h12, h21 = receptances(2 * np.pi * f, v, L, params)
    return h11, {"11": h11, "12": h12, "21": h21}[which]


@dataclass(frozen=True)
class ReceptanceFit:
    """A fitted receptance ``exp(-i Omega delay) R(i Omega)`` and its measured accuracy.

    ``max_error`` is max |H_fit - H| / max(|H|, 1e-2 |H11|) over the check grid (0.5-20 Hz);
    ``max_mag_error`` and ``max_phase_error`` [rad] are taken where |H| >= 1e-2 |H11|.
    """

    which: str
    model: RationalModel
    delay: float
    max_error: float
    max_mag_error: float
    max_phase_error: float

    def __call__(self, omega) -> np.ndarray:
        omega = np.asarray(omega, dtype=float)
        return self.model(1j * omega) * np.exp(-1j * omega * self.delay)


def _errors(Hf, H, h11):
    scale = np.maximum(np.abs(H), _FLOOR * np.abs(h11))
    err = np.abs(Hf - H) / scale
    sig = np.abs(H) >= _FLOOR * np.abs(h11)
    mag = np.abs(np.abs(Hf) - np.abs(H)) / np.abs(H)
    ph = np.abs(np.angle(Hf / H))
    return float(err.max()), float(mag[sig].max(initial=0.0)), float(ph[sig].max(initial=0.0))


def _fit_once(f, H, h11, n_pairs, tau, n_iter):
    om = 2 * np.pi * f
    target = H * np.exp(1j * om * tau)
    w = 1.0 / np.maximum(np.abs(H), _FLOOR * np.abs(h11))
    return vector_fit(1j * om, target, n_pairs, weight=w, n_iter=n_iter, f_lo_hz=0.1,
                      f_hi_hz=60.0, direct=False)


#: The folder fits are also kept in, for other processes (see :func:`use_fit_store`)
_STORE: list = [None]


def use_fit_store(folder) -> None:
    """Keep the fits in ``folder`` too (None: only in this process's memory): a fit is a file
    there named by the digest of its arguments and of the code that makes it (this package
    and the closed form it fits), written whole or not at all, so that any process asking
    for the same fit reads it instead of fitting again. A file that cannot be read is fitted
    again; a folder that cannot be written is not used."""
    _STORE[0] = Path(folder) if folder else None


@lru_cache(maxsize=1)
def _code_digest() -> str:
    root = Path(__file__).resolve().parents[1]  # catenary_model
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        if "__pycache__" not in f.parts:
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _store_path(key: tuple) -> Path | None:
    folder = _STORE[0]
    if folder is None:
        return None
    name = hashlib.sha256(json.dumps([_code_digest(), [repr(k) for k in key]]).encode()).hexdigest()[:24]
    return folder / f"fit-{name}.npz"


def _load(path: Path, which: str):
    try:
        with np.load(path, allow_pickle=False) as z:
            poles, residues, numbers = z["poles"], z["residues"], z["numbers"]
        if poles.shape != residues.shape or poles.ndim != 1 or numbers.shape != (5,):
            return None
        d, delay, err, mag, ph = (float(x) for x in numbers)
        return ReceptanceFit(which, RationalModel(poles, residues, d), delay, err, mag, ph)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):  # damaged: fitted again
        return None


def _save(path: Path, fit: "ReceptanceFit") -> None:
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".fit-", suffix=".npz")
        with os.fdopen(fd, "wb") as f:
            m = fit.model
            np.savez(f, poles=m.poles, residues=m.residues,
                     numbers=np.array([m.d, fit.delay, fit.max_error, fit.max_mag_error, fit.max_phase_error]))
        os.replace(tmp, path)
    except OSError:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


@lru_cache(maxsize=64)
def _fit_cached(param_tuple, v, L, which, tol):
    path = _store_path((param_tuple, v, L, which, tol))
    fit = _load(path, which) if path is not None and path.is_file() else None
    if fit is None:
        # one BLAS thread: the least squares' sums in an order of their own, whatever the
        # host's thread setting (a fit is ill-conditioned enough to show the difference)
        from threadpoolctl import threadpool_limits
        with threadpool_limits(limits=1, user_api="blas"):
            fit = _fit(param_tuple, v, L, which, tol)
        if path is not None:
            _save(path, fit)
    return fit


def _fit(param_tuple, v, L, which, tol):
    params = ASM2Parameters(*param_tuple)
    f = _fit_grid(params, v)
    h11, H = _closed_form(params, v, L, which, f)
    fc = _check_grid(params, v)
    h11c, Hc = _closed_form(params, v, L, which, fc)

    def evaluate(model, tau):
        Hf = model(2j * np.pi * fc) * np.exp(-2j * np.pi * fc * tau)
        return _errors(Hf, Hc, h11c)

    tau = tau_hf = 0.0
    if which != "11" and L > 0:
        # The waves between the pantographs travel for about the group delay at the top of the
        # band; a delay a little below the smallest group delay leaves R a smooth phase. The
        # best one is searched (golden section on the check error), 0 being the alternative.
        fg = np.arange(0.02, 20.0, 0.005)
        h11g, Hg = _closed_form(params, v, L, which, fg)
        gd = -np.gradient(np.unwrap(np.angle(Hg)), 2 * np.pi * fg)
        sig = (np.abs(Hg) >= _FLOOR * np.abs(h11g)) & (fg > (resonance_frequency_hz(params, v) or 0) + 0.3)
        tau_hf = float(max(0.0, gd[sig].min())) if np.any(sig) else 0.0
        if tau_hf >= _MIN_DELAY / 0.3:
            from scipy.optimize import minimize_scalar

            def trial(t):
                return np.log(evaluate(_fit_once(f, H, h11, 20, t, 8), t)[0])

            res = minimize_scalar(trial, bounds=(0.3 * tau_hf, 1.05 * tau_hf), method="bounded",
                                  options={"xatol": 0.01 * tau_hf})
            if res.fun < trial(0.0):
                tau = float(res.x)
    best = _ladder(f, H, h11, tau, tol, evaluate)
    if best[2][0] > tol and which != "11" and L > 0 and tau_hf >= _MIN_DELAY / 0.3:
        # Far apart, the coupling is a long, little-damped delay line whose check error is
        # sharply minimal at a delay a few percent under tau_hf, with other local minima: a
        # scan of the delay from the top, then the ladder again with the best one.
        scan = []
        for frac in _DELAY_SCAN:
            t = frac * tau_hf
            err = evaluate(_fit_once(f, H, h11, 20, t, 8), t)[0]
            scan.append((err, t))
            if err <= tol:
                break
        t = min(scan)[1]
        other = _ladder(f, H, h11, t, tol, evaluate)
        if other[2][0] < best[2][0]:
            best = other
    model, tau, (err, mag, ph) = best
    return ReceptanceFit(which, model, float(tau), err, mag, ph)


#: The delays the fall-back scan tries, as fractions of the smallest group delay (from the top).
_DELAY_SCAN = (0.99, 0.97, 0.95, 0.92, 0.88, 0.84, 0.78, 0.7, 0.6, 0.5, 0.4, 0.3)


def _ladder(f, H, h11, tau, tol, evaluate):
    """The best fit with delay ``tau`` as the number of pole pairs grows (12 ... 40) until
    the check error is under ``tol``: (model, tau, errors)."""
    best = None
    for n_pairs in (12, 16, 24, 32, 40):
        model = _fit_once(f, H, h11, n_pairs, tau, 12)
        errs = evaluate(model, tau)
        if best is None or errs[0] < best[2][0]:
            best = (model, tau, errs)
        if errs[0] <= tol:
            break
    return best


def fit_receptance(params: ASM2Parameters, v: float, which: str = "11", L: float = 0.0,
                   tol: float = 1e-3) -> ReceptanceFit:
    """Fit H11, H12(L) or H21(L) of ASM2 at speed v [m/s] (cached per arguments).

    The number of pole pairs grows (12 ... 40) until the check-grid error is below ``tol``;
    the best fit found is returned in any case, with its measured errors.
    """
    if which not in ("11", "12", "21"):
        raise ValueError(f"which must be '11', '12' or '21' (got {which!r})")
    if not isinstance(params, ASM2Parameters):
        raise TypeError("fit_receptance needs ASM2Parameters")
    require_nonnegative("v", v)
    require_nonnegative("L", L)
    require_in_range("fit_tolerance", tol, *FIT_TOLERANCE_RANGE)
    if resonance_frequency_hz(params, v) is None:
        raise ParameterError(f"parameter 'v' must be below the wave speed sqrt(T/mu) = "
                             f"{critical_speed(params):.1f} m/s for the ASM2 realisation (got {v:g})")
    return _fit_cached(astuple(params), float(v), float(L) if which != "11" else 0.0, which,
                       float(tol))


def clear_fit_cache() -> None:
    """Forget the fits made so far in this process (:func:`fit_receptance` caches them per
    arguments; a store of :func:`use_fit_store` keeps its files)."""
    _fit_cached.cache_clear()
