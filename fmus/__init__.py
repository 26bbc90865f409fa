"""Sources of the Subjugator FMUs.

Each sub-package is one FMU role; ``common`` is the vehicle model that the
builder copies into every FMU that needs it, under a package name unique to
that FMU (see ``orchestration/build/fmus.py``).  Modules here import each other
relatively, never through ``fmus.``, so that the copies are self-contained.
"""
