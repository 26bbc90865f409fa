"""What the FMUs share, written once: the vehicle model, the kernel loader and the FMI
base; each FMU carries the modules of it that it imports."""
