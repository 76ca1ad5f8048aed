"""The ASM2 string in time: the fitted receptances (:mod:`.fit`) stepped exactly.

In time each pole is one complex state, ``x' = a x + u(t - tau)``; a step integrates it
exactly for an input held over the step ("zoh", FMI's default), ramped linearly between
samples ("foh") or following the parabola through the newest three ("quadratic"); with
foh/quadratic the input given is the value at the end of the step. The delayed input is the
same signal shifted by ``tau``: a sum of at most four past samples per state.
"""
from __future__ import annotations

import numpy as np

from pcosim_base import ParameterError, require_in_range, require_positive
from pantograph_model.parameters import MAX_STATIC_UPLIFT
from pcosim_base.stepping import TimeStepper

from ..analytic.parameters import ASM2Parameters
from ..contacts import check_offsets
from .fit import fit_receptance

__all__ = ["ASM2Realization", "FIT_REFUSAL"]

#: A fitted receptance more than this many times ``tol`` off the closed form is refused.
FIT_REFUSAL = 10.0


def _phi1(x):
    small = np.abs(x) < 1e-8
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.expm1(x) / x
    return np.where(small, 1.0 + x / 2, out)


def _phi2(x):
    small = np.abs(x) < 1e-2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (np.expm1(x) - x) / (x * x)
    series = 0.5 + x / 6 + x**2 / 24 + x**3 / 120 + x**4 / 720
    return np.where(small, series, out)


def _phi3(x):
    small = np.abs(x) < 5e-2
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (np.expm1(x) - x - 0.5 * x * x) / (x * x * x)
    series = 1 / 6 + x / 24 + x**2 / 120 + x**3 / 720 + x**4 / 5040 + x**5 / 40320
    return np.where(small, series, out)


def _piece(a, h, s0, s1, c0, c1=0.0, c2=0.0):
    """Integral over s in [s0, s1] of exp(a (h - s)) (c0 + c1 q + c2 q^2), q = (s - s0)/(s1 - s0)."""
    d = s1 - s0
    if d <= 0:
        return np.zeros_like(a)
    x = a * d
    return np.exp(a * (h - s1)) * d * (c0 * _phi1(x) + c1 * _phi2(x) + 2.0 * c2 * _phi3(x))


_Q = np.linalg.inv(np.array([[1.0, 0.0, 0.0], [1.0, 0.5, 0.25], [1.0, 1.0, 1.0]]))


def _lagrange_piece(a, h, s0, s1, nodes):
    """Weights of the samples at positions ``nodes`` [s] for the interpolant through them,
    integrated against exp(a (h - s)) over [s0, s1]."""
    nodes = np.asarray(nodes, dtype=float)
    out = []
    for k in range(nodes.size):
        others = np.delete(nodes, k)

        def basis(s):
            return np.prod([(s - o) / (nodes[k] - o) for o in others])

        vals = np.array([basis(s0), basis(0.5 * (s0 + s1)), basis(s1)])
        c0, c1, c2 = _Q @ vals
        out.append(_piece(a, h, s0, s1, c0, c1, c2))
    return out


def _input_weights(a, h, theta, hold):
    """Weights of input samples m, m+1, m+2, m+3 back (columns) for a delay (m + theta) h.

    zoh: sample j is held over [t_n - j h + tau, t_n - (j - 1) h + tau); foh/quadratic: sample j
    sits at s = (1 - j + m + theta) h (s from the start of the step) and the input between two
    samples is the line through them, or the parabola through them and the one before.
    """
    t = theta * h
    G = np.zeros((a.size, 4), dtype=complex)
    if hold == "zoh":
        G[:, 0] = _piece(a, h, t, h, 1.0)
        G[:, 1] = _piece(a, h, 0.0, t, 1.0)
        return G
    deg = 1 if hold == "foh" else 2
    pos = lambda j: (1 - j + theta) * h  # noqa: E731  (j counted from m)
    # piece [t, h] lies between samples 1 (at t) and 0 (at h + t); piece [0, t] between 2 and 1
    for lo, hi, newest in ((t, h, 0), (0.0, t, 1)):
        if hi - lo <= 0:
            continue
        lags = list(range(newest + deg, newest - 1, -1))
        for j, w in zip(lags, _lagrange_piece(a, h, lo, hi, [pos(j) for j in lags])):
            G[:, j] += w
    return G


class ASM2Realization(TimeStepper):
    """ASM2 string under N moving contact forces, stepped in time.

    Inputs are the contact forces [N] of pantographs 1..N; outputs the wire displacements [m]
    under them; pantograph i runs at x = v t + d_i (:mod:`catenary_model.contacts`: point 1
    leads, point N trails at x = v t; two pantographs: d = (L, 0)). Every pair of points is
    coupled by the fitted receptance H(d_i - d_j) (H12 ahead of a load, H21 behind it). The
    state starts at the steady deflection under ``mean_forces``.

    Parameters
    ----------
    params : ASM2Parameters
    v : float
        Speed [m/s], 0 <= v < v_c.
    n_pantographs : int
        N when ``offsets`` is not given: 1, or 2 with ``separation``.
    separation : float
        L [m] > 0 for two pantographs.
    offsets : sequence of float or None
        The N pantographs' distances ahead of the trailing one [m], decreasing, the last 0.
    h : float or None
        Step [s]; the discretisation is exact for it (a different step size is refused).
        None: taken from the first step.
    mean_forces : sequence of float
        Contact forces the string is in steady equilibrium with at the start [N]: one for
        all, or one per pantograph.
    hold : {"zoh", "foh"}
    tol : float
        Target relative error of the fitted receptances over 0.5-20 Hz.
    """

    _state_attrs = ("x", "_xu", "_xd", "_buf", "_pos", "h", "_last_ratio", "_ht", "_hu", "_dd_newest")
    _mutable_state = ("_buf",)

    def __init__(self, params: ASM2Parameters, v: float, n_pantographs: int = 1,
                 separation: float = 0.0, h: float | None = None, mean_forces=(0.0, 0.0),
                 hold: str = "zoh", tol: float = 1e-3, offsets=None) -> None:
        if offsets is None:
            if n_pantographs not in (1, 2):
                raise ParameterError(f"parameter 'n_pantographs' must be 1 or 2 without 'offsets' "
                                     f"(got {n_pantographs})")
            if n_pantographs == 2:
                require_positive("L", separation)
            offsets = (float(separation), 0.0) if n_pantographs == 2 else (0.0,)
        d = check_offsets(offsets)
        n = len(d)
        self.input_names = tuple(f"F_contact_{i + 1}" for i in range(n))
        self.output_names = tuple(f"w_{i + 1}" for i in range(n))
        super().__init__(hold=hold)
        if h is not None:
            require_positive("h", h)
        self.params, self.v, self.n, self.offsets = params, float(v), n, d
        self.separation = d[0] if n == 2 else 0.0
        f11 = fit_receptance(params, v, "11", tol=tol)
        self.fits = {"11": f11}
        blocks = []
        for i_out in range(n):  # row by row: the block order of the states
            for i_in in range(n):
                xi = d[i_out] - d[i_in]
                if xi == 0.0:
                    blocks.append((f11, i_in, i_out))
                    continue
                fit = fit_receptance(params, v, "12" if xi > 0 else "21", abs(xi), tol=tol)
                if fit.max_error > FIT_REFUSAL * tol:
                    raise ParameterError(
                        f"the receptance between contact points {i_out + 1} and {i_in + 1} ({abs(xi):g} m apart) "
                        f"could not be fitted at {v:g} m/s: error {fit.max_error:.2g} with 40 pole pairs "
                        f"(parameter 'fit_tolerance' {tol:g}; valid: errors up to {FIT_REFUSAL:g} times it)")
                self.fits[f"{i_out + 1}{i_in + 1}"] = fit
                blocks.append((fit, i_in, i_out))
        a, c, inp, out, tau = [], [], [], [], []
        for fit, i_in, i_out in blocks:
            m = fit.model
            a.append(m.poles)
            c.append(m.residues * m.output_weights)
            inp.append(np.full(m.poles.size, i_in))
            out.append(np.full(m.poles.size, i_out))
            tau.append(np.full(m.poles.size, fit.delay))
        self._a = np.concatenate(a)
        self._c = np.concatenate(c)
        self._inp = np.concatenate(inp)
        self._out = np.concatenate(out)
        self._tau = np.concatenate(tau)
        mf = np.atleast_1d(np.asarray(mean_forces, dtype=float))
        if mf.size < self.n and np.ptp(mf) > 0:
            raise ParameterError(f"parameter 'mean_forces' must give one force for all pantographs or one for "
                                 f"each of the {self.n} (got {mf.size})")
        Fm = np.zeros(self.n) + (mf[: self.n] if mf.size >= self.n else mf[0])
        for F in Fm:  # the pantographs' mean forces: the pantographs' own range
            require_in_range("F_mean", F, 0.0, MAX_STATIC_UPLIFT, "N")
        self._Fm = Fm
        # steady state under constant inputs: x = -u / a, the whole history equal to u
        self.x = -Fm[self._inp] / self._a
        self.h = None
        self._jac_for = None  # the (step, ratio) self._jac (step_jacobian) is for
        self._last_ratio = 1.0  # the last step's step_ratio
        self._buf = np.zeros(0)
        self._xu = self._xd = np.zeros(0, dtype=complex)
        self._pos = 0
        self._ht = self._hu = self._dd_newest = None  # the timed history, once the step has changed
        self._inputs = Fm.copy()
        self._prev_inputs = Fm.copy()
        self._prev2_inputs = Fm.copy()
        if h is not None:
            self._set_step(h)

    def _set_step(self, h: float) -> None:
        self.h = self._h0 = float(h)
        self._var_cache = {}
        steps = self._tau / self.h
        m = np.floor(steps + 1e-12).astype(int)
        theta = np.clip(steps - m, 0.0, 1.0)
        theta[theta < 1e-12] = 0.0
        E = np.exp(self._a * self.h)
        G = np.empty((self._a.size, 4), dtype=complex)
        for th in np.unique(theta):
            sel = theta == th
            G[sel] = _input_weights(self._a[sel], self.h, th, self.hold)
        # States driven without delay: one product with the newest three input samples of all
        # channels, [u_(n+1), u_n, u_(n-1)]. Delayed states: one product with four samples of
        # the history per block of one channel and one delay.
        und = (m == 0) & (theta == 0.0)
        self._und, self._dl = np.flatnonzero(und), np.flatnonzero(~und)
        n_ch, iu = self.n, np.flatnonzero(und)
        self._Eu = E[und]
        Au = np.zeros((iu.size, 3 * n_ch), dtype=complex)
        for j in range(3):
            Au[np.arange(iu.size), j * n_ch + self._inp[iu]] = G[iu, j]
        self._Au = Au
        self._nbuf = int(m.max()) + 5
        self._write = np.arange(n_ch) * self._nbuf
        idl = np.flatnonzero(~und)
        self._Ed = E[~und]
        keys = sorted({(int(self._inp[i]), int(m[i])) for i in idl})
        self._lags = np.array([mm + j for _, mm in keys for j in range(4)], dtype=int)
        self._bases = np.array([ch * self._nbuf for ch, _ in keys for _ in range(4)], dtype=int)
        Ad = np.zeros((idl.size, 4 * len(keys)), dtype=complex)
        for r, i in enumerate(idl):
            b = keys.index((int(self._inp[i]), int(m[i])))
            Ad[r, 4 * b:4 * b + 4] = G[i]
        self._Ad = Ad
        self._buf = np.repeat(self._Fm[:, None], self._nbuf, axis=1).ravel()  # history: the steady force
        n_out = self.n
        self._Wu = (self._out[und][None, :] == np.arange(n_out)[:, None]).astype(float)
        self._Wd = (self._out[~und][None, :] == np.arange(n_out)[:, None]).astype(float)
        self._cu, self._cd = self._c[und], self._c[~und]
        self._xu, self._xd = self.x[und].copy(), self.x[~und].copy()
        groups = {}  # the delayed states by the force that drives them and their delay
        for r, i in enumerate(self._dl):
            groups.setdefault((int(self._inp[i]), float(self._tau[i])), []).append(r)
        self._groups = [(c, tau, np.array(rows)) for (c, tau), rows in groups.items()]

    def modes(self) -> dict:
        """The realisation as independent complex modes, for another implementation of this
        stepper: ``a`` the poles [1/s], ``c`` the residues with their output weights
        [m/(N s)], ``inp`` the contact point whose force drives each mode, ``out`` the point
        it acts at, ``tau`` its delay [s]; w_i = sum over the modes acting at i of Re(c x),
        x' = a x + F_inp(t - tau)."""
        return {"a": self._a.copy(), "c": self._c.copy(), "inp": self._inp.copy(), "out": self._out.copy(),
                "tau": self._tau.copy()}

    def step_jacobian(self) -> np.ndarray:
        """d w(t_n+1) / d F(t_n+1) of the last step, (n, n) [m/N]: the weight of the newest
        input sample in the states it drives at once, and in the delayed ones whose delay is
        under a step; the same for every step of one size (the discretisation is exact and
        time-invariant)."""
        n = self.n
        if self.h is None:
            return np.zeros((n, n))
        rho = self._last_ratio
        if self._jac_for == (self.h, rho) and self._ht is None:
            return self._jac
        Au = self._undelayed(self.h, rho)[1]
        D = self._Wu @ (self._cu[:, None] * Au[:, :n]).real
        if self._ht is not None:
            D = D + self._dd_newest
        elif self._dl.size:
            newest = np.flatnonzero(self._lags == 0)
            Dd = self._Wd @ (self._cd[:, None] * self._Ad[:, newest]).real
            for col, k in zip(Dd.T, newest):
                D[:, self._bases[k] // self._nbuf] += col
        self._jac, self._jac_for = D, (self.h, rho)
        return D

    def _undelayed(self, h: float, rho: float):
        """(E, A) of the states driven without delay for a step of ``h`` whose previous one
        was ``rho`` times as long (where the quadratic hold's oldest sample sits); those of
        the set-up step unless the step changed."""
        if h == self._h0 and (rho == 1.0 or self.hold != "quadratic"):
            return self._Eu, self._Au
        key = (h, rho if self.hold == "quadratic" else 1.0)
        hit = self._var_cache.get(key)
        if hit is None:
            a = self._a[self._und]
            if self.hold == "zoh":
                G = [_piece(a, h, 0.0, h, 1.0), 0.0 * a, 0.0 * a]
            elif self.hold == "foh":
                G = _lagrange_piece(a, h, 0.0, h, [h, 0.0]) + [0.0 * a]
            else:
                G = _lagrange_piece(a, h, 0.0, h, [h, 0.0, -rho * h])
            n_ch, iu = self.n, self._und
            A = np.zeros((iu.size, 3 * n_ch), dtype=complex)
            for j in range(3):
                A[np.arange(iu.size), j * n_ch + self._inp[iu]] = G[j]
            hit = (np.exp(a * h), A)
            if len(self._var_cache) < 64:
                self._var_cache[key] = hit
        return hit

    @property
    def n_states(self) -> int:
        return self._a.size

    def _step_impl(self, h: float) -> None:
        if self.h is None:
            if self.n_steps:
                raise ParameterError("the step size must be fixed before stepping on")
            self._set_step(h)
        if abs(h - self.h) > 1e-9 * self.h:
            if self._dl.size and self._ht is None:
                self._to_timed()
            self.h = h
        u_new = self._inputs
        U = np.concatenate((u_new, self._prev_inputs, self._prev2_inputs))
        self._last_ratio = self.step_ratio(h)
        Eu, Au = self._undelayed(self.h, self._last_ratio)
        self._xu = Eu * self._xu + Au @ U
        if self._ht is not None:
            self._timed_step(h, u_new)
        elif self._dl.size:
            pos = self._pos = (self._pos + 1) % self._nbuf
            buf = self._buf
            buf[self._write + pos] = u_new  # newest sample: lag 0
            u = buf[self._bases + (pos - self._lags) % self._nbuf]
            self._xd = self._Ed * self._xd + self._Ad @ u

    # -- delay lines of changing steps: a history of samples with their times ------------------

    def _to_timed(self) -> None:
        """From the ring of equal steps to a history with times (relative to now, <= 0)."""
        nbuf = self._nbuf
        lagged = self._buf.reshape(self.n, nbuf)[:, (self._pos - np.arange(nbuf)) % nbuf]  # [:, j]: j steps back
        self._ht = -np.arange(nbuf)[::-1] * self.h
        self._hu = lagged[:, ::-1].copy()

    def _timed_step(self, h: float, u_new) -> None:
        """The delayed states over a step of h: each mode's input, F(t - tau), is the hold's
        interpolant of the history (the sample at a piece's end held over it, or the line or
        parabola through the samples at and before it), integrated exactly piece by piece."""
        T = np.append(self._ht, h)  # times from the step's start
        Uh = np.concatenate([self._hu, np.asarray(u_new, float)[:, None]], axis=1)
        deg = {"zoh": 0, "foh": 1, "quadratic": 2}[self.hold]
        newest = np.zeros((self.n, self.n))
        xd = self._xd.copy()  # a saved state may hold the array
        for c, tau, rows in self._groups:
            idx = self._dl[rows]
            a = self._a[idx]
            acc = np.zeros(a.size, dtype=complex)
            w_new = np.zeros(a.size, dtype=complex)
            lo_t, hi_t = -tau, h - tau  # the window of history times
            if lo_t < T[0]:  # before the oldest sample: it, constant
                acc += _piece(a, h, 0.0, min(T[0], hi_t) + tau, 1.0) * Uh[c, 0]
            first = max(int(np.searchsorted(T, lo_t, side="right")), 1)
            for i in range(first, T.size):
                if T[i - 1] >= hi_t:
                    break
                s0, s1 = max(T[i - 1], lo_t) + tau, min(T[i], hi_t) + tau
                nodes = list(range(max(i - deg, 0), i + 1)) if deg else [i]
                if deg == 0:
                    ws = [_piece(a, h, s0, s1, 1.0)]
                else:
                    ws = _lagrange_piece(a, h, s0, s1, [T[j] + tau for j in nodes])
                for j, w in zip(nodes, ws):
                    acc += w * Uh[c, j]
                    if j == T.size - 1:
                        w_new += w
            xd[rows] = np.exp(a * h) * xd[rows] + acc
            for o in range(self.n):
                sel = self._out[idx] == o
                newest[o, c] += float((self._c[idx][sel] * w_new[sel]).real.sum())
        self._xd, self._dd_newest = xd, newest
        keep = max(int(np.searchsorted(T, h - max(tau for _, tau, _ in self._groups))) - 3, 0)
        self._ht, self._hu = T[keep:] - h, Uh[:, keep:]

    def outputs(self) -> np.ndarray:
        if self.h is None:  # not stepped yet: the steady state
            return np.bincount(self._out, weights=(self._c * self.x).real, minlength=self.n)
        y = self._Wu @ (self._cu * self._xu).real
        if self._dl.size:
            y = y + self._Wd @ (self._cd * self._xd).real
        return y

    def frequency_response(self, omega):
        """The realised continuous-time receptances at omega [rad/s]: '11' (every point under
        its own load) and 'ij' (at point i from the load at point j, i != j)."""
        return {k: f(omega) for k, f in self.fits.items()}
