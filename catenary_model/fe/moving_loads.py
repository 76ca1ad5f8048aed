"""The contact points that move along the FE catenary's contact wire.

Contact point i runs at ``x0 + offsets[i] + v t``, at a speed ``v`` below the contact wire's
wave speed (:func:`check_speed`; :func:`speed_ratio` and :data:`RECOMMENDED_SPEED_RATIO` for
how close to it a run is). A contact force is spread to the nodes of the contact-wire element
under its point with the Hermite shape functions (:func:`~.elements.hermite`); the same
functions give the wire's displacement at the contact points. :class:`MovingLoads` holds this
geometry for the HHT stepper (:class:`~.dynamics.FEDynamics`).
"""
from __future__ import annotations

import numpy as np

from pcosim_base import ParameterError
from pcosim_base.stepping import StepError

from .assembly import FEModel
from .elements import hermite

__all__ = ["MovingLoads", "check_speed", "speed_ratio", "RECOMMENDED_SPEED_RATIO"]


#: The highest speed recommended for a line, as a fraction of its contact wire's wave speed
#: (EN 50119: at most 70 %; beyond it the wire's uplift and the force scatter grow fast).
RECOMMENDED_SPEED_RATIO = 0.7


def check_speed(model: FEModel, v: float, name: str = "v") -> float:
    """The train speed ``v`` [m/s] if >= 0 and below the contact wire's wave speed, where a
    moving load no longer meets a wave ahead of it (the response is a shock), else
    :class:`ParameterError` naming the parameter ``name``. Above
    :data:`RECOMMENDED_SPEED_RATIO` of it a run is legal but unusual: see :func:`speed_ratio`."""
    v = float(v)
    c = model.design.contact_wire.wave_speed
    if not 0.0 <= v < c:
        raise ParameterError(f"parameter '{name}' must be in [0, {c:.1f}) m/s, below the contact wire's wave "
                             f"speed sqrt(T/(rho A)) (got {v:g})")
    return v


def speed_ratio(model: FEModel, v: float) -> float:
    """``v`` over the contact wire's wave speed (EN 50119 recommends at most 0.7)."""
    return float(v) / model.design.contact_wire.wave_speed


class MovingLoads:
    """The contact points of a stepper over the FE model, and their loads and displacements.

    A mixin of :class:`~.dynamics.FEDynamics`: it reads ``model`` (:class:`FEModel`), ``x0``,
    ``offsets``, ``v``, ``time`` and ``u`` (the displacements from the static configuration)
    and keeps the last few elements found in ``_elem_cache`` (a dict).
    """

    def positions(self, t: float) -> np.ndarray:
        return self.x0 + self.offsets + self.v * t

    def _element(self, x: float):
        """(dofs, Hermite shape functions) of the contact-wire element under x; the last few
        are cached (the retries of a step and the next step ask for the same points)."""
        x = float(x)
        hit = self._elem_cache.get(x)
        if hit is not None:
            return hit
        xc = self.model.x_contact
        if not xc[0] <= x <= xc[-1]:
            raise StepError(f"contact point at x = {x:.3f} m has left the line [{xc[0]:g}, {xc[-1]:g}] m")
        e = int(min(np.searchsorted(xc, x, side="right") - 1, xc.size - 2))
        l = float(xc[e + 1] - xc[e])
        N = np.array(hermite((x - float(xc[e])) / l, l))
        rl, rr = self.model.contact_rot_dof[e]
        dofs = np.array([self.model.contact_dof[e], rl, self.model.contact_dof[e + 1], rr])
        if len(self._elem_cache) > 8:
            self._elem_cache.clear()
        self._elem_cache[x] = (dofs, N)
        return dofs, N

    def _load_terms(self, t: float, F) -> tuple[np.ndarray, np.ndarray]:
        """(dofs, values) of the nodal loads of contact forces F at time t (a few per force)."""
        dofs, vals = [], []
        for x, Fi in zip(self.positions(t), F):
            d, N = self._element(x)
            ok = d >= 0
            dofs.append(d[ok])
            vals.append(Fi * N[ok])
        return np.concatenate(dofs), np.concatenate(vals)

    def _load(self, t: float, F) -> np.ndarray:
        f = np.zeros(self.model.n_dof)
        for x, Fi in zip(self.positions(t), F):
            dofs, N = self._element(x)
            ok = dofs >= 0
            np.add.at(f, dofs[ok], Fi * N[ok])
        return f

    def wire_displacement(self, t: float | None = None, u: np.ndarray | None = None) -> np.ndarray:
        t = self.time if t is None else t
        u = self.u if u is None else u
        out = []
        for x in self.positions(t):
            dofs, N = self._element(x)
            ok = dofs >= 0
            out.append(float(N[ok] @ u[dofs[ok]]))
        return np.array(out)
