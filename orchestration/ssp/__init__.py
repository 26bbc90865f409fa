"""SSP 1.0 system structure files: the data model, reading and writing, .ssp packages,
and the project's own systems."""
