"""An installed toolkit builds its FMUs and writes its system files on first use, into
the user's data folder (orchestration.paths.DATA_ROOT); a checkout is built by
``make build`` and is left alone."""
from __future__ import annotations

import sys

from orchestration.paths import FMU_DIRECTORY, IN_CHECKOUT, SYSTEMS_DIRECTORY

STAMP = FMU_DIRECTORY / ".built-stamp"


def ensure_built() -> None:
    """Build the FMUs and the system files if this installation has not yet."""
    if IN_CHECKOUT or STAMP.is_file():
        return
    from orchestration.build.fmus import build_all
    from orchestration.build.kernels import KernelCompileError
    from orchestration.catalog import FMU_SOURCES
    from orchestration.systems import write_system_files
    print(f"subjugator: first use: building the {len(FMU_SOURCES)} FMUs into {FMU_DIRECTORY} "
          f"(compiling the model kernels takes a few minutes, once)", file=sys.stderr, flush=True)
    try:
        build_all(FMU_DIRECTORY, progress=True)
    except KernelCompileError as error:
        print(f"subjugator: the kernels did not compile ({str(error).splitlines()[0]}); building FMUs that "
              f"run them as Python (slower, same results)", file=sys.stderr, flush=True)
        build_all(FMU_DIRECTORY, compile_kernels=False, progress=True)
    write_system_files(SYSTEMS_DIRECTORY)
    STAMP.write_text("built\n", encoding="utf-8")
