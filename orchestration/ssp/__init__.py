"""SSP 1.0 system structure files: the data model (.model), reading (.reader) and
writing (.writer); .package makes and opens .ssp archives, .variants writes changes
into a system.  Plain SSP: the project's own systems are subjugator.systems'."""
from .model import (FMU_MIME, NAMESPACES, TYPES, Component, Connection, Connector, SystemStructure,
                    parse_value)
from .reader import check_connections, read_ssd
from .writer import write_ssd

__all__ = ["FMU_MIME", "NAMESPACES", "TYPES", "Component", "Connection", "Connector", "SystemStructure",
           "check_connections", "parse_value", "read_ssd", "write_ssd"]
