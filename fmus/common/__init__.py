"""The vehicle model shared by every FMU: written once, bundled into each."""
