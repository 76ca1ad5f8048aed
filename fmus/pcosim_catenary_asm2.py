"""FMU `CatenaryASM2`: the ASM2 string as a moving-frame receptance model (FMI 2.0 CS, pythonfmu).

Inputs ``F_contact_i`` [N]; outputs the wire heights ``z_wire_i`` [m] at the contact points
and their positions ``x_i`` [m], i = 1..n_pantographs (up to ``MAX_PANTOGRAPHS`` ports).
Pantograph i runs at ``x_start + v t + d_i`` with the offsets d from ``n_pantographs``, ``L``
and ``offsets`` (``catenary_model.contacts``): two pantographs, point 1 leads at
``x_start + v t + L`` and point 2 trails at ``x_start + v t``; the ports beyond
n_pantographs repeat the trailing point.
``z_wire = z0(x) + w`` with z0 the initial height (a file or harmonics of a span) and ``w``
from ``catenary_model.realization.ASM2Realization`` (fitted receptances, exact in time), which starts at
the steady deflection under ``F_mean``. This class only registers variables and delegates.
"""
from __future__ import annotations

import numpy as np
from pythonfmu import Fmi2Slave

from catenary_model.analytic import SEED_ASM2
from catenary_model.analytic.profile import DEFAULT_SPAN_LENGTH
from pcosim_fmus.call_rules import Fmi2Status, StateAndRealIO
from pcosim_fmus.wrapper import pin_globals
from pcosim_fmus.variables import add_step_derivatives, get_reals, hold_mode, register_table
from pcosim_fmus.catenary_ports import (CATENARY_DERIVATIVES, CATENARY_INTERFACE, CATENARY_POINT_OUTPUTS,
                                        catenary_derivative_rows, catenary_jacobian, contact_inputs,
                                        contact_offsets_of, contact_parameters, write_points)

_TABLE = CATENARY_INTERFACE + catenary_derivative_rows() + [
    ("T", "parameter", "fixed", "N", "string tension", SEED_ASM2.T),
    ("k", "parameter", "fixed", "N/m2", "support stiffness per unit length", SEED_ASM2.k),
    ("mu", "parameter", "fixed", "kg/m", "linear density", SEED_ASM2.mu),
    ("alpha", "parameter", "fixed", "1/s", "mass-proportional Rayleigh coefficient", SEED_ASM2.alpha),
    ("beta", "parameter", "fixed", "s", "stiffness-proportional Rayleigh coefficient", SEED_ASM2.beta),
] + contact_parameters(0.0, "steady") + [
    ("z0_file", "parameter", "fixed", "",
     "initial contact-wire height over one span: file of 'x z' columns (empty: use z0_harmonics)", ""),
    ("z0_harmonics", "parameter", "fixed", "",
     "initial height as harmonics of the span: 'n:amplitude_mm[:phase_deg]' separated by commas", "7:3.0,8:2.5"),
    ("span_length", "parameter", "fixed", "m", "span length for z0_harmonics", DEFAULT_SPAN_LENGTH),
    ("z0_mean", "parameter", "fixed", "m", "mean initial height for z0_harmonics", 5.3),
    ("fit_tolerance", "parameter", "fixed", "", "target relative error of the fitted receptances, 0.5-20 Hz", 1e-3),
    ("input_interpolation", "parameter", "fixed", "",
     "0: forces are held over a step (FMI default); 1: they are the values at the end of the step "
     "and ramp from the previous ones; 2: the parabola through them and the two previous", 0),
]

_DEPENDENCIES = {n: [] for n in CATENARY_POINT_OUTPUTS}


class CatenaryASM2(StateAndRealIO, Fmi2Slave):
    TABLE = _TABLE
    DEPENDENCIES = _DEPENDENCIES
    # steps of any size: with several pantographs the delay lines keep their samples' times once the step changes
    author = "pcosim"
    description = "ASM2 catenary (string on a visco-elastic layer, Kelvin-Voigt damping) for 1 to 8 moving pantographs"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_table(self, self.TABLE)
        self.model = None
        self._extra_state = {}
        self._in_init = False
        self._built_for = None

    def _signature(self):
        return tuple(getattr(self, row[0]) for row in _TABLE if row[1] == "parameter")

    def get_real(self, vrs):
        # Outputs are valid in initialisation mode too (some masters, libcosim among them,
        # read them there to initialise the FMUs connected to them): build on first demand.
        if self.model is None and self._in_init:
            self._build()
        return get_reals(self, vrs)

    def enter_initialization_mode(self):
        self._in_init = True

    def exit_initialization_mode(self):
        if self.model is None or self._built_for != self._signature():
            self._build()
        self._in_init = False

    def _build(self):
        import catenary_model as cm
        from pcosim_fmus import use_the_fit_store_named
        use_the_fit_store_named()
        try:
            self.check_parameters()
            params = cm.ASM2Parameters(T=self.T, k=self.k, mu=self.mu, alpha=self.alpha, beta=self.beta)
            offsets = contact_offsets_of(self)
            if not (np.isfinite(self.speed) and self.speed > 0):
                raise ValueError(f"parameter 'speed' must be > 0 m/s (got {self.speed:g})")
            if self.speed >= cm.critical_speed(params):
                raise ValueError(f"parameter 'speed' must be below the wave speed sqrt(T/mu) = "
                                 f"{cm.critical_speed(params):.1f} m/s (got {self.speed:g})")
            if self.z0_file:
                profile = cm.read_profile(self.z0_file)
            else:
                if not self.span_length > 0:
                    raise ValueError(f"parameter 'span_length' must be > 0 (got {self.span_length:g})")
                try:
                    amps = cm.parse_harmonics(self.z0_harmonics)
                except cm.ProfileError as exc:
                    raise cm.ProfileError(f"parameter 'z0_harmonics' {exc}") from None
                profile = cm.harmonic_profile(self.span_length, amps, mean=self.z0_mean,
                                              samples=cm.harmonic_samples(amps))
            self.model = cm.ASM2Realization(params, self.speed, offsets=offsets, mean_forces=(self.F_mean,),
                                         hold=hold_mode(self.input_interpolation),
                                         tol=self.fit_tolerance)
        except ValueError as exc:
            self.log(str(exc), Fmi2Status.error)
            raise
        # z0 as a fine periodic table (band-limited interpolation of the samples' Fourier series)
        x0, dx, zs = profile.table()
        self._z0 = zs.tolist()  # a plain list: read twice per step
        self._dx, self._x0, self._span = dx, x0, profile.span_length
        for name, fit in self.model.fits.items():
            self.log(f"H{name}: {fit.model.poles.size} poles, delay {fit.delay:.4f} s, max error "
                     f"{fit.max_error:.2e} (|H| {fit.max_mag_error:.2e}, phase {fit.max_phase_error:.2e} rad) "
                     f"over 0.5-20 Hz", Fmi2Status.ok)
        self._extra_state = {"t": 0.0}
        self._built_for = self._signature()
        self._publish()

    def export_data(self) -> dict:
        """What a native export of this FMU needs, for the parameters set now: the fitted
        realisation ``model`` (its ``modes()``, ``fits``, ``offsets`` and ``n``), the initial
        height as the periodic table ``z0_table`` = (x0, dx, z values, span) [m] and the largest
        mean force ``max_mean_force`` [N]. A bad parameter raises ValueError naming it."""
        from pantograph_model import MAX_STATIC_UPLIFT
        self._build()
        return {"model": self.model, "z0_table": (self._x0, self._dx, list(self._z0), self._span),
                "max_mean_force": MAX_STATIC_UPLIFT}

    def _z0_at(self, x: float) -> float:
        """Linear interpolation in the 5 mm table of the periodic initial height."""
        s = ((x - self._x0) % self._span) / self._dx
        i = int(s)
        z = self._z0
        return z[i] + (s - i) * (z[i + 1] - z[i])

    def _publish(self, out=None):
        t = self._extra_state["t"]
        w = (self.model.outputs() if out is None else out).tolist()
        x = [self.x_start + self.speed * t + d for d in self.model.offsets]
        write_points(self, x, w, [self._z0_at(xi) + wi for xi, wi in zip(x, w)])

    def do_step(self, current_time, step_size):
        try:
            self.model.set_inputs(contact_inputs(self, self.model.n))
            out = self.model.step(step_size)
        except Exception as exc:
            self.log(f"t = {current_time + step_size:.6g} s: {exc}", Fmi2Status.error)
            raise
        self._extra_state["t"] = current_time + step_size
        self._publish(out)
        return True


add_step_derivatives(CatenaryASM2, CATENARY_DERIVATIVES, catenary_jacobian)
pin_globals(globals())  # work-arounds for pythonfmu's native wrapper (see pcosim_fmus.wrapper)
