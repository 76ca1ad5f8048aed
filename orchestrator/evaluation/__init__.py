"""What a run's results are compared with, beyond its own statistics: the models' closed
forms (:mod:`.closed_form`: a ``CatenaryASM2`` run against Eqs. 24-30, 45), and the
check of a scenario's lumped pantograph for it (:mod:`.lumped`).

The one part of the master that may use the model packages (for their closed forms, never
their FMUs); the run (:mod:`orchestrator.run`) calls it on the record it has made.
"""
