"""The project's systems: each one a declarative SystemDefinition (.definition, the
project's own in .definitions), all built into SSP system structures by one builder
(.builder) from the FMU classes' declarations.  subjugator.ssp stays plain SSP:
it knows nothing of these."""
from .builder import build_system, component, write_system_files
from .definition import Link, Part, SystemDefinition
from .definitions import SYSTEMS

__all__ = ["Link", "Part", "SYSTEMS", "SystemDefinition", "build_system", "component", "write_system_files"]
