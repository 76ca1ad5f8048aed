"""Explicit (weak) coupling, one sweep of the FMUs a step: :class:`Jacobi` (all in
parallel from the outputs at the start of the step) and :class:`GaussSeidel` (one after the
other, each with the newest outputs of the others).
"""
from __future__ import annotations

from .base import Algorithm

__all__ = ["Jacobi", "GaussSeidel"]


class Jacobi(Algorithm):
    """All instances step in parallel from the outputs at the start of the step."""

    name = "jacobi"

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        inputs = [n.gather(nodes) for n in nodes]
        for node, u in zip(nodes, inputs):
            if node.in_names:
                node.set_in(u)
        for node in nodes:
            node.inst.do_step(t, h)
        for node in nodes:
            node.out = node.get_out()
        return 1


class GaussSeidel(Algorithm):
    """Instances step one after the other, each with the newest outputs of the others."""

    name = "gauss-seidel"

    def __init__(self, order: list[int]):
        self.order = order

    def step(self, exe) -> int:
        t, h = exe.time, exe.step_size
        nodes = exe.nodes
        for i in self.order:
            node = nodes[i]
            if node.in_names:
                node.set_in(node.gather(nodes))
            node.inst.do_step(t, h)
            node.out = node.get_out()
        return 1
