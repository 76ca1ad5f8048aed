"""Damaged FMU state images given to native FMUs, in a process of their own (a crash shows as
its exit status): ``python -m tests.native.state_images [--stride=K] SEED N_RANDOM FMU...``
prints one JSON object per FMU with the counts of each kind of image and what became of it.

For each FMU an instance is initialised and stepped, its state S saved and serialised into the
image I, and a reference continuation from S recorded. Then, each time from S:

- random: I with 1 to 3 random bytes changed;
- structured: the 8 bytes at every 4-byte offset of I set to 0, to all ones, to -1.0 or to
  NaN, *with the checksum made right again*
  (what a crafted image, or a bug in a tool that edits images, gives): the model's own checks;
- truncated and extended: I shortened or lengthened;
- foreign: the images of the other FMUs given.

Every image goes through fmi2DeSerializeFMUstate and, if accepted, fmi2SetFMUstate. A refused
image must leave the instance unchanged (the next steps equal the reference bit for bit) and
be logged with a reason; an accepted one must step without a crash.
"""
from __future__ import annotations

import ctypes
import json
import math
import struct
import sys

import numpy as np
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2FMUstate

from tests.native.support import Driver

#: the FMI layer's image header: magic, version (4 bytes each), size, checksum (8 bytes each)
CHECKSUM_AT = 16
STEPS, H = 20, 1e-3


def _checksum(data: bytes) -> int:
    """FNV-1a (64 bit) of the image, its checksum field taken as 0 (as the FMUs compute it)."""
    h = 14695981039346656037
    for b in data[:CHECKSUM_AT] + bytes(8) + data[CHECKSUM_AT + 8:]:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def _sealed(data: bytearray) -> bytes:
    struct.pack_into("<Q", data, CHECKSUM_AT, _checksum(bytes(data)))
    return bytes(data)


class Subject:
    """One FMU's instance, stepped to the state S, with its image and reference continuation."""

    def __init__(self, path):
        self.d = Driver(path)
        self.inp = next(n for n in ("z_wire", "F_contact_1") if n in self.d.vars)
        self.out = next(n for n in ("F_contact", "z_wire_1") if n in self.d.vars)
        self.good = 5.3 if self.inp == "z_wire" else 150.0
        self.d.init(inputs={self.inp: self.good})
        for k in range(STEPS):
            self.d.step(H, **{self.inp: self._input(k)})
        self.t0 = self.d.t
        self.state = self.d.fmu.getFMUstate()
        self.image = self.d.fmu.serializeFMUstate(self.state)
        self.reference = self._continue()

    def _input(self, k: int) -> float:
        return self.good * (1.0 + 0.002 * math.sin(0.7 * k))

    def _continue(self) -> np.ndarray:
        """Restore S, take three steps; the outputs after each."""
        self.d.fmu.setFMUstate(self.state)
        self.d.t = self.t0
        out = []
        for k in range(3):
            self.d.step(H, **{self.inp: self._input(STEPS + k)})
            out.append(self.d.reals([self.out])[0])
        return np.array(out)

    def offer(self, image: bytes) -> str:
        """'deserialise' or 'set' (where it was refused, the instance unchanged and the reason
        logged) or 'accepted' (it stepped without a crash); raises AssertionError otherwise."""
        self.d.fmu.setFMUstate(self.state)
        logged = len(self.d.log)
        st = fmi2FMUstate()
        buf = ctypes.create_string_buffer(image, len(image))
        where = None
        try:
            self.d.fmu.fmi2DeSerializeFMUstate(self.d.fmu.component, buf, len(image), ctypes.byref(st))
        except FMICallException as exc:
            assert exc.status == 3, exc.status  # fmi2Error
            where = "deserialise"
        if where is None:
            try:
                self.d.fmu.setFMUstate(st)
            except FMICallException as exc:
                assert exc.status == 3, exc.status
                where = "set"
            self.d.fmu.freeFMUstate(st)
        if where is None:
            try:
                for k in range(3):
                    self.d.step(H, **{self.inp: self._input(STEPS + k)})
            except FMICallException:
                pass  # a state the model accepts may still be one it cannot step on: refused, logged
            return "accepted"
        assert any(s == 3 and "refused" in m for s, m in self.d.log[logged:]), self.d.log[logged:]
        again = self._continue()
        assert np.array_equal(again, self.reference), (again, self.reference)
        return where


def _structured(image: bytes, stride: int) -> list[bytes]:
    """Every ``stride``-th 4-byte offset of the image (with stride 1: every field of either
    width, at either alignment) overwritten by each of four 8-byte words, the checksum made
    right again."""
    out = []
    for at in range(0, len(image) - 3, 4 * stride):
        if CHECKSUM_AT <= at < CHECKSUM_AT + 8:
            continue
        for word in (b"\0" * 8, b"\xff" * 8, struct.pack("<d", -1.0), struct.pack("<d", float("nan"))):
            data = bytearray(image)
            data[at:at + 8] = word[: len(image) - at]
            out.append(_sealed(data))
    return out


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    stride = 1
    if args and args[0].startswith("--stride="):
        stride, args = int(args[0].split("=", 1)[1]), args[1:]
    seed, n_random, paths = int(args[0]), int(args[1]), args[2:]
    rng = np.random.default_rng(seed)
    subjects = [Subject(p) for p in paths]
    for s in subjects:
        kinds = {"random": [], "structured": [], "truncated": [], "foreign": []}
        for _ in range(n_random):
            data = bytearray(s.image)
            for at in rng.choice(len(data), rng.integers(1, 4), replace=False):
                data[at] ^= int(rng.integers(1, 256))
            kinds["random"].append(bytes(data))
        kinds["structured"] = _structured(s.image, stride)
        kinds["truncated"] = [s.image[:n] for n in (0, 1, 16, 40, len(s.image) // 2, len(s.image) - 1)] + [
            s.image + b"\0", s.image + s.image]
        kinds["foreign"] = [o.image for o in subjects if o is not s]
        counts = {}
        for kind, images in kinds.items():
            c = counts.setdefault(kind, {"tried": 0, "deserialise": 0, "set": 0, "accepted": 0})
            for image in images:
                c["tried"] += 1
                c[s.offer(image)] += 1
        print(json.dumps({"fmu": s.d.md.modelName, "image_bytes": len(s.image), "counts": counts}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
