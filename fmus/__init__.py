"""Sources of the Subjugator FMUs.

Each sub-package is one FMU role; ``common`` is what the roles share: the vehicle
model, the kernel loader and the FMI base.  The builder copies into each FMU the
modules its class imports, under a package name unique to that FMU (see
``orchestration/build/fmus.py``).  Modules here import each other relatively,
never through ``fmus.``, so that the copies are self-contained.

A module's name says its layer (tests/unit/test_layers.py checks it):

* ``*_kernel.py``: a compiled kernel, the one place its equations are written
  (``#pythran export``; docs/kernels.md), and ``*_kernel_<part>.py``, a part of
  one or more kernels (no exports), compiled into their twins;
* a plain name: a kernel's numpy face, a control law, the vehicle model or
  another piece of the domain; none imports the FMU layer;
* ``fmi_*.py`` (the generic FMI base, which knows no vehicle) and ``*_fmu.py``
  (the FMU classes and the FMU helpers that know the vehicle): the FMU layer.
"""
