"""The Subjugator plant FMU: the true vehicle, eqs 1-15, and its sensors."""
