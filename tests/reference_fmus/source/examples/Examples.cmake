# The upstream examples are not part of this copy: only the FMUs are built here.
