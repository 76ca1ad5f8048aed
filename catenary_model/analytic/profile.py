"""Initial contact-wire height over one span and its Fourier series (paper Eqs. 26-27).

File format (text): two columns ``x [m]`` and ``z [m]`` separated by commas or whitespace,
lines starting with ``#`` are comments. Samples are uniformly spaced over one span. The
span length is read from a comment ``# span_length_m = 65`` when present; if the last sample
then lies one span after the first, that repeated sample is dropped. Without the comment,
a last sample equal to the first (to 1e-6 of the peak-to-peak height) is taken as the
repeated endpoint and the span is ``x[-1] - x[0]``; otherwise the span is the number of
samples times the spacing (endpoint excluded). The spacing may deviate from uniform by 1 %
of a step (rounded positions); the Fourier sums use the actual positions.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pcosim_base import ParameterError, require_positive

__all__ = ["ProfileError", "HeightProfile", "read_profile", "write_profile", "harmonic_profile", "harmonic_samples",
           "parse_harmonic", "parse_harmonics", "MAX_HARMONIC", "MAX_PROFILE_SAMPLES", "MAX_PROFILE_BYTES",
           "MAX_AMPLITUDE", "MAX_MEAN_HEIGHT", "DEFAULT_SPAN_LENGTH"]


class ProfileError(ParameterError):
    """The height-profile file or its samples cannot be used."""


#: Highest harmonic number a height profile may be given with.
MAX_HARMONIC = 20_000

#: Most samples a height profile may have over one span: 1 mm spacing over a 65 m span, and
#: every harmonic up to MAX_HARMONIC resolved.
MAX_PROFILE_SAMPLES = 65_536

#: Largest profile file read [bytes]: MAX_PROFILE_SAMPLES lines of two numbers with room for
#: comments and long number formats.
MAX_PROFILE_BYTES = 16 * 2**20

#: Largest distance of a height from the profile's mean [m] (and largest harmonic amplitude).
MAX_AMPLITUDE = 1.0

#: Largest mean contact-wire height [m] (in magnitude).
MAX_MEAN_HEIGHT = 100.0

#: Span [m] of a profile given as harmonics when none is named (the seed line's).
DEFAULT_SPAN_LENGTH = 65.0

#: The spacing of the height table a time-stepping catenary interpolates in [m]
#: (:meth:`HeightProfile.table`): 5 mm, where linear interpolation of the span harmonics up
#: to 20 Hz at 300 km/h errs by less than a micrometre.
TABLE_SPACING = 0.005

_SPAN_RE = re.compile(r"^#\s*span_length_m\s*[=:]\s*([-+0-9.eE]+)")


@dataclass(frozen=True)
class HeightProfile:
    """Contact-wire height samples over one span of a periodic line.

    Attributes
    ----------
    x : ndarray
        Uniform sample positions [m], ``x[0] + j * span_length / N``.
    z : ndarray
        Heights [m].
    span_length : float
        Period of the line [m].
    """

    x: np.ndarray
    z: np.ndarray
    span_length: float

    def __post_init__(self) -> None:
        x = np.asarray(self.x, dtype=float)
        z = np.asarray(self.z, dtype=float)
        require_positive("span_length", self.span_length)
        if x.ndim != 1 or x.shape != z.shape:
            raise ProfileError(f"height profile: x and z must be 1-D of equal length "
                               f"(got {x.shape} and {z.shape})")
        if x.size < 4:
            raise ProfileError(f"height profile: needs at least 4 samples over the span (got {x.size})")
        if x.size > MAX_PROFILE_SAMPLES:
            raise ProfileError(f"height profile: at most {MAX_PROFILE_SAMPLES} samples over the span "
                               f"(got {x.size})")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise ProfileError("height profile: samples must be finite numbers")
        mean, dev = float(z.mean()), float(np.max(np.abs(z - z.mean())))
        if not abs(mean) <= MAX_MEAN_HEIGHT:
            raise ProfileError(f"height profile: the mean height must be within {MAX_MEAN_HEIGHT:g} m of 0 "
                               f"(got {mean:g} m)")
        if not dev <= MAX_AMPLITUDE:
            raise ProfileError(f"height profile: every height must be within {MAX_AMPLITUDE:g} m of the mean "
                               f"{mean:g} m (got one {dev:g} m from it)")
        dx = self.span_length / x.size
        expected = x[0] + dx * np.arange(x.size)
        if np.max(np.abs(x - expected)) > 1e-2 * dx:
            raise ProfileError(
                f"height profile: samples must be uniformly spaced over one span of "
                f"{self.span_length:g} m (spacing {dx:g} m, endpoint excluded)"
            )
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    @property
    def mean(self) -> float:
        """Z0, the mean height [m] (Eq. 26)."""
        return float(self.z.mean())

    def harmonics(self, n_max: int | None = None):
        """Complex Fourier coefficients Z_n, n = 1..n_max (Eq. 26), and k_n = 2 pi n / span (Eq. 27).

        With ``z(x) = Z0 + sum_n Re(Z_n exp(i k_n x))``. Returns ``(n, k_n, Z_n)``.
        """
        N = self.z.size
        n_top = (N - 1) // 2  # below Nyquist, so every coefficient is a full cosine pair
        if n_max is None:
            n_max = n_top
        if not 1 <= n_max <= n_top:
            raise ProfileError(f"parameter 'n_max' must be in 1..{n_top} for {N} samples (got {n_max})")
        n = np.arange(1, n_max + 1)
        kn = 2.0 * np.pi * n / self.span_length
        # Eq. 26 at the actual positions x_j = u_j + d_j (u_j uniform, |d_j| <= 1 % of a step):
        # exp(-i k d) = sum_m (-i k d)^m / m!, so Z_n is a short sum of DFTs of z d^m - exact
        # to round-off in O(N log N) time and memory.
        u = self.x[0] + self.span_length * np.arange(N) / N
        d = self.x - u
        kd = float(kn[-1] * np.max(np.abs(d)))
        term, Zn, m = self.z.astype(complex), np.zeros(n_max, dtype=complex), 0
        coeff = np.ones(n_max, dtype=complex)
        while True:
            Zn += coeff * np.fft.fft(term)[1 : n_max + 1]
            m += 1
            if kd ** m / math.factorial(m) < 1e-17 or m > 40:
                break
            term = term * d
            coeff = coeff * (-1j * kn) / m
        Zn *= (2.0 / N) * np.exp(-1j * kn * self.x[0])
        return n, kn, Zn

    def resample(self, n_points: int):
        """The band-limited (Fourier) interpolation on ``n_points`` uniform positions over the
        span, from ``x[0]``: returns ``(x, z)``. Exact for the samples' Fourier series, by FFT."""
        N = self.z.size
        if n_points < N:
            raise ProfileError(f"resample needs at least the {N} samples (got {n_points})")
        spec = np.fft.rfft(self.z)
        if N % 2 == 0:  # split the Nyquist term so the interpolant stays real and symmetric
            spec[-1] *= 0.5
        padded = np.zeros(n_points // 2 + 1, dtype=complex)
        padded[: spec.size] = spec
        z = np.fft.irfft(padded, n_points) * (n_points / N)
        x = self.x[0] + self.span_length * np.arange(n_points) / n_points
        return x, z

    def table(self, spacing: float = TABLE_SPACING):
        """The periodic table of the band-limited height a time-stepping catenary interpolates
        linearly: ``(x0, dx, z)`` with ``z`` the resampled heights at ``x0 + i dx`` for
        i = 0..n and the first repeated at the end (n a power of two, dx <= ``spacing``, at
        least the samples' count)."""
        n_tab = max(self.z.size, 1 << int(np.ceil(np.log2(self.span_length / spacing))))
        xs, zs = self.resample(n_tab)
        return float(xs[0]), self.span_length / n_tab, np.append(zs, zs[0])

    def evaluate(self, x, n_max: int | None = None) -> np.ndarray:
        """Height from the Fourier series at positions x [m] (periodic)."""
        n, kn, Zn = self.harmonics(n_max)
        x = np.asarray(x, dtype=float)
        return self.mean + (Zn * np.exp(1j * x[..., None] * kn)).real.sum(axis=-1)


def harmonic_samples(amplitudes: dict) -> int:
    """Samples per span for a profile of the harmonics ``amplitudes`` ({n: Z_n}): at least
    520, and 4 n_max + 8, well beyond what resolves the highest."""
    n_max = max(amplitudes) if amplitudes else 1
    return max(520, 4 * n_max + 8)


def harmonic_profile(span_length: float, amplitudes: dict[int, complex], mean: float = 0.0,
                     samples: int = 520) -> HeightProfile:
    """A profile made of given harmonics: ``z = mean + sum Re(Z_n exp(i 2 pi n x / span))``."""
    require_positive("span_length", span_length)
    x = span_length * np.arange(samples) / samples
    z = np.full(samples, float(mean))
    for n, Z in amplitudes.items():
        if int(n) < 1 or 2 * int(n) >= samples:
            raise ProfileError(f"harmonic number must be in 1..{(samples - 1) // 2} (got {n})")
        z += (complex(Z) * np.exp(2j * np.pi * int(n) * x / span_length)).real
    return HeightProfile(x, z, span_length)


def parse_harmonic(text: str) -> tuple[int, complex]:
    """One harmonic of the height, ``N:AMPLITUDE_MM[:PHASE_DEG]`` -> (n, Z_n [m]) with
    Z_n = amplitude exp(i phase); n in 1..MAX_HARMONIC, |amplitude| <= 1000 mm. The
    :class:`ProfileError` says what is wrong without naming where the text came from."""
    parts = text.strip().split(":")
    try:
        if len(parts) not in (2, 3):
            raise ValueError
        n = int(parts[0])
        amp = float(parts[1]) * 1e-3
        ph = np.deg2rad(float(parts[2])) if len(parts) == 3 else 0.0
    except ValueError:
        raise ProfileError(f"must be N:AMPLITUDE_MM[:PHASE_DEG], e.g. 7:3.5:90 (got {text!r})") from None
    if not 1 <= n <= MAX_HARMONIC:
        raise ProfileError(f"number must be in 1..{MAX_HARMONIC} (got {n})")
    if not (np.isfinite(amp) and abs(amp) <= MAX_AMPLITUDE and np.isfinite(ph)):
        raise ProfileError(f"amplitude must be finite and at most {1e3 * MAX_AMPLITUDE:g} mm, phase finite "
                           f"(got {text!r})")
    return n, amp * np.exp(1j * ph)


def parse_harmonics(text: str) -> dict[int, complex]:
    """Comma-separated harmonics (:func:`parse_harmonic`), e.g. ``'7:3.0,8:2.5:90'`` ->
    {n: Z_n [m]}; a harmonic given twice adds up."""
    out: dict[int, complex] = {}
    for item in (s.strip() for s in text.split(",")):
        if item:
            n, Z = parse_harmonic(item)
            out[n] = out.get(n, 0) + Z
    return out


def read_profile(path: str | Path, span_length: float | None = None) -> HeightProfile:
    """Read a height profile file (format in the module docstring)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_PROFILE_BYTES:
            raise ProfileError(f"height profile '{path}' is {size / 2**20:.1f} MiB: at most "
                               f"{MAX_PROFILE_BYTES / 2**20:g} MiB ({MAX_PROFILE_SAMPLES} samples) are read")
        text = path.read_text()
    except FileNotFoundError:
        raise ProfileError(f"height profile '{path}' does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProfileError(f"height profile '{path}' cannot be read: {exc}") from None
    header_span = None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _SPAN_RE.match(s)
            if m:
                try:
                    header_span = float(m.group(1))
                except ValueError:
                    raise ProfileError(f"height profile '{path}' line {lineno}: span_length_m "
                                       f"must be a number (got {m.group(1)!r})") from None
            continue
        parts = [p for p in re.split(r"[,\s;]+", s) if p]
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if not rows:  # a column header line such as "x,z"
                continue
            raise ProfileError(f"height profile '{path}' line {lineno}: expected two numbers "
                               f"'x z', got {s!r}") from None
        if len(vals) != 2:
            raise ProfileError(f"height profile '{path}' line {lineno}: expected two numbers "
                               f"'x z', got {len(vals)}")
        rows.append(vals)
    if not rows:
        raise ProfileError(f"height profile '{path}' holds no samples")
    data = np.asarray(rows)
    x, z = data[:, 0], data[:, 1]
    span = span_length if span_length is not None else header_span
    if x.size < 4:
        raise ProfileError(f"height profile '{path}' needs at least 4 samples over the span "
                           f"(got {x.size})")
    if span is None:
        if abs(z[-1] - z[0]) <= 1e-6 * np.ptp(z) + 1e-15 * abs(z[0]):  # repeated endpoint
            span = x[-1] - x[0]
            x, z = x[:-1], z[:-1]
        else:
            span = (x[-1] - x[0]) * x.size / (x.size - 1)
    elif abs((x[-1] - x[0]) - span) <= 1e-2 * span / (x.size - 1):
        x, z = x[:-1], z[:-1]
    if not (np.isfinite(span) and span > 0):
        raise ProfileError(f"height profile '{path}': the span length must be > 0 m (got {span:g})")
    try:
        return HeightProfile(x, z, float(span))
    except ProfileError as exc:
        raise ProfileError(f"{exc} in '{path}'") from None


def write_profile(path: str | Path, profile: HeightProfile, comment: str = "") -> Path:
    """Write a profile in the format that :func:`read_profile` reads."""
    path = Path(path)
    header = [f"span_length_m = {profile.span_length:.12g}", "x [m], z [m]"]
    if comment:
        header.insert(0, comment)
    np.savetxt(path, np.column_stack([profile.x, profile.z]), delimiter=", ", fmt="%.17g",
               header="\n".join(header), comments="# ")
    return path
