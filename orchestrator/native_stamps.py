"""How a native export is known again: the digest of what it is made from, computed before
any of it is (:func:`input_key`), and the digests an exported FMU records
(``documentation/export.json``: :func:`stamp`, :func:`restamp`)."""
from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path

from .build import package_dir

__all__ = ["EXPORT_PACKAGES", "input_key", "stamp", "restamp"]


#: The packages whose files a native export is made from (the FMU classes and their variable
#: tables, the models that compute the data fixed at export, the C sources).
EXPORT_PACKAGES = ("pcosim_base", "pcosim_fmus", "catenary_model", "pantograph_model")


def input_key(name: str, parameters: dict, pantograph, identifier, compile: bool, files) -> str:
    """The digest of everything an export is made from, known before any of it is computed:
    the FMU's name, identifier and parameters (with the contents of the files they name), the
    pantograph file's contents, the files of :data:`EXPORT_PACKAGES` and ``files`` (the
    exporter's own, the FMI headers), the compiler; an FMU exported from the same key is
    reused as it is."""
    h = hashlib.sha256(json.dumps([name, identifier, compile, os.environ.get("CC", "cc"),
                                   sorted((k, str(v)) for k, v in parameters.items())]).encode())
    named = [Path(pantograph)] if pantograph is not None else []
    named += [Path(v) for v in parameters.values() if isinstance(v, str) and v and Path(v).is_file()]
    for f in named:
        try:
            h.update(Path(f).read_bytes())
        except OSError:
            pass  # the export itself says what is wrong with the file
    for pkg in EXPORT_PACKAGES:
        root = package_dir(pkg)
        for f in sorted(root.rglob("*")):
            if f.suffix in (".py", ".toml", ".c", ".h") and "__pycache__" not in f.parts:
                h.update(f"{pkg}/{f.relative_to(root).as_posix()}".encode())
                h.update(f.read_bytes())
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()


def stamp(fmu: Path, field: str = "sources_sha256") -> str | None:
    """A digest the export recorded in the FMU's ``documentation/export.json``."""
    try:
        with zipfile.ZipFile(fmu) as z:
            return json.loads(z.read("documentation/export.json")).get(field)
    except (OSError, KeyError, ValueError, AttributeError, zipfile.BadZipFile):
        return None


def restamp(fmu: Path, key: str) -> None:
    """Record the inputs' digest in an up-to-date FMU exported from the same data by other
    inputs (e.g. parameters given in another unit), so that the next export finds it at once."""
    tmp = fmu.with_name(f".{fmu.name}.{os.getpid()}.partial")
    try:
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "documentation/export.json":
                    data = json.dumps({**json.loads(data), "inputs_sha256": key}, indent=2).encode()
                zout.writestr(item, data)
        tmp.replace(fmu)
    except OSError:
        tmp.unlink(missing_ok=True)  # only a shortcut is lost
