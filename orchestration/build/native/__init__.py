"""Our native FMI 2.0 co-simulation wrapper for pythonfmu slaves (fmi2_python.cpp, the
translation unit that includes its parts, one C++ file per concern) and the code that
compiles it and installs it into the built FMUs (wrapper.py)."""
