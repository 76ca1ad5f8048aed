"""FMU `PcosimBenchSource` for benchmarks/master_overhead.py: the least work an FMU can do.

Input ``u``, output ``y``; a step sets ``y = 0.5 u + 1`` (with the sink, a loop that settles at
a fixed point). Bundles ``pcosim_fmus`` (its ``wrapper``) only for ``pin_globals`` (pythonfmu 0.7's
loader releases the script's globals once too often on every instantiation).
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from pcosim_fmus.wrapper import pin_globals


class PcosimBenchSource(Fmi2Slave):
    author = "pcosim"
    description = "trivial benchmark FMU: y = 0.5 u + 1 each step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 1.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.y = 0.5 * self.u + 1.0
        return True


pin_globals(globals())  # balances a reference pythonfmu's loader releases (see pcosim_fmus.wrapper)
