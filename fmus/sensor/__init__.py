"""The sensor FMUs: each reads only the plant's true state (the minimal plant contract)."""
