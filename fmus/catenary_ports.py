"""The interface every pcosim catenary FMU shares: the contact-point ports 1..MAX_PANTOGRAPHS,
their step derivatives, the moving contact points' parameters and the helpers that read the
inputs and write the outputs of N points."""
from __future__ import annotations

from pcosim_base.stepping import step_derivative_name

from .variables import step_derivative_rows

__all__ = ["MAX_PANTOGRAPHS", "CATENARY_INTERFACE", "CATENARY_POINT_OUTPUTS", "CATENARY_DERIVATIVES",
           "catenary_derivative_rows", "catenary_jacobian", "contact_parameters", "contact_offsets_of",
           "write_points", "contact_inputs"]

#: The most pantographs a catenary FMU takes: the number of its contact-point ports.
MAX_PANTOGRAPHS = 8


def _catenary_interface():
    rows = []
    for kind, name, unit, what in (
            ("input", "F_contact", "N", "contact force of pantograph {i}{role}, > 0 pushes the wire up"),
            ("output", "z_wire", "m", "contact-wire height at point {i}{role}"),
            ("output", "x", "m", "position of contact point {i}"),
            ("output", "w", "m", "wire displacement at point {i} from its initial height")):
        for i in range(1, MAX_PANTOGRAPHS + 1):
            role = " (leading)" if i == 1 else ""
            rows.append((f"{name}_{i}", kind, "continuous", unit, what.format(i=i, role=role), 0.0))
    return rows


#: The interface every catenary FMU shares (name, causality, variability, unit, description,
#: start): ports 1..MAX_PANTOGRAPHS; pantograph 1 leads, pantograph n_pantographs trails, and
#: the ports beyond n_pantographs repeat the trailing point (their inputs act nowhere).
CATENARY_INTERFACE = _catenary_interface()

#: The names of the per-point outputs of each port: z_wire_i, x_i, w_i.
CATENARY_POINT_OUTPUTS = tuple(f"{name}_{i}" for name in ("z_wire", "x", "w") for i in range(1, MAX_PANTOGRAPHS + 1))


def _catenary_derivatives():
    ports = range(1, MAX_PANTOGRAPHS + 1)
    return [(step_derivative_name(f"z_wire_{i}", f"F_contact_{j}"), i - 1, j - 1) for i in ports for j in ports]


#: The step derivatives every catenary FMU gives: (output name, point i - 1, force j - 1) for
#: d z_wire_i / d F_contact_j over the last step (the compliance between the contact points).
CATENARY_DERIVATIVES = _catenary_derivatives()



def catenary_derivative_rows() -> list:
    """The rows of :data:`CATENARY_DERIVATIVES` (both catenary FMUs)."""
    return step_derivative_rows(CATENARY_DERIVATIVES, "m/N", lambda i, j: (
        f"d z_wire_{i + 1} / d F_contact_{j + 1}: the wire's compliance at contact point {i + 1} to the force "
        f"at point {j + 1}"))


def catenary_jacobian(slave):
    """The model's step derivatives as the catenary FMUs' outputs index them (ports
    1..MAX_PANTOGRAPHS; the ports beyond the model's N points repeat its trailing point, and
    their forces act nowhere)."""
    import numpy as np
    J = slave.model.step_jacobian()
    n = J.shape[0]
    if n == MAX_PANTOGRAPHS:
        return J
    out = np.zeros((MAX_PANTOGRAPHS, MAX_PANTOGRAPHS))
    out[:n, :n] = J
    out[n:, :n] = J[n - 1]
    return out


def contact_parameters(x_start: float, start_state: str) -> list:
    """The parameters of the moving contact points every catenary FMU has: speed, number of
    pantographs, separation or offsets (``catenary_model.contacts``), start position
    ``x_start`` [m] and the force the line starts in equilibrium with (``start_state``: which
    equilibrium, e.g. "steady" or "static")."""
    from pantograph_model import SEED_UPLIFT
    return [
        ("speed", "parameter", "fixed", "m/s", "train speed", 300.0 / 3.6),
        ("n_pantographs", "parameter", "fixed", "", f"number of pantographs, 1 to {MAX_PANTOGRAPHS}", 1),
        ("L", "parameter", "fixed", "m", "separation of the pantographs (two or more, equally spaced, when "
                                         "'offsets' is empty)", 200.0),
        ("offsets", "parameter", "fixed", "", "distances [m] of pantographs 1..n_pantographs ahead of the trailing "
                                              "one, comma-separated, decreasing, the last 0 (empty: spacings of L)", ""),
        ("x_start", "parameter", "fixed", "m", "position of the trailing (or only) pantograph at t = 0", x_start),
        ("F_mean", "parameter", "fixed", "N", f"contact force the line is in {start_state} equilibrium with at t = 0",
         SEED_UPLIFT),
    ]


def contact_offsets_of(slave) -> tuple:
    """The FMU's contact-point offsets from its parameters n_pantographs, L and offsets, or a
    ValueError naming the parameter and its valid range."""
    from catenary_model.contacts import contact_offsets
    if not 1 <= slave.n_pantographs <= MAX_PANTOGRAPHS:
        raise ValueError(f"parameter 'n_pantographs' must be in [1, {MAX_PANTOGRAPHS}] (got {slave.n_pantographs})")
    return contact_offsets(slave.n_pantographs, slave.L, slave.offsets)


def write_points(slave, x, w, z) -> None:
    """Set the per-point outputs x_i, w_i, z_wire_i of ports 1..MAX_PANTOGRAPHS from the N
    points' values (sequences); the ports beyond N repeat point N."""
    n = len(x)
    for i in range(MAX_PANTOGRAPHS):
        k = i if i < n else n - 1
        setattr(slave, f"x_{i + 1}", x[k])
        setattr(slave, f"w_{i + 1}", w[k])
        setattr(slave, f"z_wire_{i + 1}", z[k])


def contact_inputs(slave, n: int) -> tuple:
    """The contact forces F_contact_1..n of the FMU's N points."""
    return tuple(getattr(slave, f"F_contact_{i + 1}") for i in range(n))
