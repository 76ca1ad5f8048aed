"""Typed parameters of a lumped pantograph: a vertical chain of masses, head first (SI units)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pcosim_base import ParameterError, read_toml, require, require_in_range

__all__ = ["PantographParameters", "SEED_PANTOGRAPH", "EN50318_PANTOGRAPH", "SEED_UPLIFT", "MAX_STATIC_UPLIFT"]

#: The largest static uplift a pantograph may be given [N]: tens of times the 70-120 N of
#: EN 50367, so that no real pantograph is refused; a negative one would pull the wire down.
MAX_STATIC_UPLIFT = 10_000.0


@dataclass(frozen=True)
class PantographParameters:
    """A chain of ``n`` masses moving vertically, head first (paper Fig. 2a, Table A.5).

    Spring ``k[i]`` and damper ``c[i]`` join mass ``i`` to mass ``i + 1``; the last pair joins
    the lowest mass to the car roof. The contact with the wire is a penalty spring ``k_h``
    on the head; the uplift ``F_static`` acts on the lowest mass.
    """

    m: tuple[float, ...] = (6.6, 5.8, 5.8)  # masses, head first [kg]
    c: tuple[float, ...] = (0.0, 0.0, 70.0)  # dampers below each mass [N s/m]
    k: tuple[float, ...] = (7000.0, 14100.0, 80.0)  # springs below each mass [N/m]
    k_h: float = 50_000.0  # penalty contact stiffness [N/m]
    F_static: float = 0.0  # static uplift on the lowest mass = mean contact force [N]
    name: str = field(default="seed 3-mass pantograph", compare=False)

    def __post_init__(self) -> None:
        for attr in ("m", "c", "k"):
            try:
                object.__setattr__(self, attr, tuple(float(x) for x in getattr(self, attr)))
            except (TypeError, ValueError):
                raise ParameterError(f"parameter '{attr}' must be a list of numbers, one per mass "
                                     f"(got {getattr(self, attr)!r})") from None
        n = len(self.m)
        if n == 0:
            raise ParameterError("parameter 'm' must list at least one mass (got none)")
        for attr in ("c", "k"):
            if len(getattr(self, attr)) != n:
                raise ParameterError(
                    f"parameter '{attr}' must have one value per mass ({n}), "
                    f"got {len(getattr(self, attr))}"
                )
        for i in range(n):  # numbered from 1 (the head), as the masses of the paper and the FMUs
            require(f"m[{i + 1}]", self.m[i], positive=True)
            require(f"c[{i + 1}]", self.c[i], positive=False)
            require(f"k[{i + 1}]", self.k[i], positive=False)
        require("k_h", self.k_h, positive=True)
        try:
            F = float(self.F_static)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter 'F_static' must be a number (got {self.F_static!r})") from None
        object.__setattr__(self, "F_static", require_in_range("F_static", F, 0.0, MAX_STATIC_UPLIFT, "N"))

    @property
    def n_masses(self) -> int:
        return len(self.m)

    def to_dict(self) -> dict:
        return {"name": self.name, "m": list(self.m), "c": list(self.c), "k": list(self.k),
                "k_h": self.k_h, "F_static": self.F_static}

    @classmethod
    def from_dict(cls, data: dict) -> "PantographParameters":
        """Build from a mapping with keys m, c, k (lists, head first), k_h, F_static, name."""
        known = {"name", "m", "c", "k", "k_h", "F_static"}
        if not isinstance(data, dict):
            raise ParameterError(f"pantograph data must be a table of {sorted(known)} "
                                 f"(got {type(data).__name__})")
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(
                f"unknown pantograph key(s) {unknown}; valid keys are {sorted(known)}"
            )
        missing = [key for key in ("m", "c", "k") if key not in data]
        if missing:
            raise ParameterError(f"pantograph data lacks {missing}: give m, c and k, one value "
                                 "per mass, head first")
        clean: dict = {}
        for key, value in data.items():
            if key == "name":
                clean[key] = str(value)
            elif key in ("m", "c", "k"):
                vals = value if isinstance(value, (list, tuple)) else [value]
                if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in vals):
                    raise ParameterError(f"parameter '{key}' must be a list of numbers (got {value!r})")
                clean[key] = tuple(float(x) for x in vals)
            else:
                if not isinstance(value, (int, float)) or isinstance(value, bool):
                    raise ParameterError(f"parameter '{key}' must be a number (got {value!r})")
                clean[key] = float(value)
        return cls(**clean)

    @classmethod
    def from_toml(cls, path: str | Path) -> "PantographParameters":
        """Read a table ``[pantograph]`` (or a top-level table) from a TOML file."""
        data = read_toml(path, "pantograph file", ParameterError)
        return cls.from_dict(data.get("pantograph", data))


#: The paper's 3-mass pantograph (Table A.5), k_h = 50 kN/m.
SEED_PANTOGRAPH = PantographParameters()

#: The uplift the pantograph FMUs and the catenary FMUs' ``F_mean`` default to: the largest
#: mean contact force allowed at 300 km/h, 0.00097 v^2 + 70 N (the seed paper's Eq. 41) [N].
SEED_UPLIFT = 157.3

#: A 2-mass pantograph with the EN 50318 reference values as secondary sources give them
#: (m = 7.2, 15 kg; k = 4200, 50 N/m; c = 10, 90 N s/m; about 120 N), k_h = 50 kN/m.
EN50318_PANTOGRAPH = PantographParameters(m=(7.2, 15.0), c=(10.0, 90.0), k=(4200.0, 50.0), k_h=50_000.0,
                                          F_static=120.0, name="EN 50318 2-mass pantograph")
