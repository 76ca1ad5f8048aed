"""The applications built on the models and the master: the ``pcosim`` command line
(:mod:`.cli`: argparse and dispatch) and what its commands run -- co-simulation of
scenarios (:mod:`.cosim`), the closed form (:mod:`.analytic`, :mod:`.analytic_demo`), the
static FE analyses of a design (:mod:`.fe_static`) and the seed paper's figures
(:mod:`.paper`)."""
__all__ = ["cli", "cosim", "analytic", "analytic_demo", "fe_static", "paper"]
