"""The TOML reader of every input file (scenarios, studies, designs, pantographs)."""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import InputError

__all__ = ["read_toml"]


def read_toml(path, what: str, error: type[InputError] = InputError) -> dict:
    """Parse a TOML file; a missing, unreadable or malformed file raises ``error`` with a
    one-line message naming ``what`` it is ("scenario file", "design file", ...)."""
    p = Path(path)
    try:
        return tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise error(f"{what} '{p}' does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{what} '{p}' cannot be read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} '{p}' is not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{what} '{p}' is nested too deeply to be read") from None
