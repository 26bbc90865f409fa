"""What every FMU shares, written once and bundled into each: the vehicle model,
the kernel loader and the FMI base."""
