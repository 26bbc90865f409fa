"""System identification: from recorded runs (what a real vehicle logs) to the vehicle
model's parameters with their uncertainty, as an SSP parameter values file."""
