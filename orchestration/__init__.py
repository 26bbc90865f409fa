"""The fmpy-based master algorithm, the FMU builder and the command line of the Subjugator toolkit."""
