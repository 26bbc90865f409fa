"""The reference-path FMU (the "desired state" block of Figure 3)."""
