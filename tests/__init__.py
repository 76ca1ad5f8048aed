"""The pcosim test suite, grouped by layer: analytic, pantograph, fe, fmus, master, apps."""
