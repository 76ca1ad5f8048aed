"""The pcosim master side: command line and demos (the FMI co-simulation master from issue 3)."""
__all__: list[str] = []
