"""Controller FMUs: sliding mode (eqs 17-33) and the drop-ins with its interface."""
