"""Sources of the Subjugator FMUs.

Each sub-package is one FMU role; ``common`` is the vehicle model and the FMI
base that the builder copies into every FMU, under a package name unique to
that FMU (see ``orchestration/build/fmus.py``).  Modules here import each other
relatively, never through ``fmus.``, so that the copies are self-contained.

A module's name says its layer (tests/unit/test_layers.py checks it):

* ``*_kernel.py``: a compiled kernel, the one place its equations are written
  (``#pythran export``; docs/kernels.md);
* a plain name: a kernel's numpy face, a control law, the vehicle model or
  another piece of the domain; none imports the FMU layer;
* ``fmi_*.py`` (the generic FMI base, which knows no vehicle) and ``*_fmu.py``
  (the FMU classes and the FMU helpers that know the vehicle): the FMU layer.
"""
