"""Build the FMUs with pythonfmu, each self-contained and with unique module names.

pythonfmu imports every FMU's script into one shared interpreter by module
name, so two FMUs whose modules share a name collide in one process.  Each
FMU here therefore carries its own copy of the modules it uses inside a
package named after the FMU (``subjugatorplant_fmu.common.vehicle`` and
``subjugatorekf_fmu.common.vehicle`` are different modules), and the script
pythonfmu loads is a one-line shim that imports the model class from it.
An FMU carries only the modules its class's module imports, relatively and
transitively (:func:`bundled_modules`), with the packages' ``__init__.py``:
the guidance FMU, for one, has no vehicle dynamics and no plant kernel.

Kernel modules (``#pythran export``, see ``orchestration/build/kernels.py``) are
compiled before staging and each FMU ships the compiled twin of every kernel it
carries, beside the source, so the FMU runs compiled where the twin imports and
falls back to the source elsewhere.  ``SUBJUGATOR_KERNELS=python`` builds FMUs
without twins.  Every module of the packages also ships as checked-hash byte
code (``orchestration/build/bytecode.py``).
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from pythonfmu.builder import FmuBuilder

from subjugator.fmus.common.compiled import kernel_hash, relative_imports
from subjugator.build import kernels as kernel_compiler
from subjugator.build.bytecode import add_bytecode
from subjugator.build.kernels import KernelCompileError
from subjugator.build.native import wrapper as native_wrapper
from subjugator.build.record import COMPILED, PYTHON, write_record
from subjugator.catalog import FMU_SOURCES, FmuSource
from subjugator.paths import DATA_ROOT, FMU_DIRECTORY, FMU_SOURCES_DIRECTORY, REPO

SOURCES = FMU_SOURCES_DIRECTORY
#: Where the compiled FMI wrapper (orchestration/build/native/fmi2_python.cpp) is kept.
WRAPPER_DIRECTORY = DATA_ROOT / "build" / "native"
DEFAULT_DESTINATION = FMU_DIRECTORY


def bundled_modules(spec: FmuSource) -> set[Path]:
    """The modules of fmus/ that ``spec``'s FMU ships, relative to fmus/: its listed
    modules, every module they import relatively, transitively (a kernel's parts, the
    FMI base, the vehicle model ...), and the ``__init__.py`` of each package on the way
    (a relative import needs its package)."""
    root = SOURCES.resolve()
    pending = [root / spec.role / f"{m}.py" for m in spec.modules]
    needed: set[Path] = set()
    while pending:
        path = pending.pop().resolve()
        if path in needed:
            continue
        needed.add(path)
        pending.extend(p for p in relative_imports(path) if p.resolve().is_relative_to(root))
    for path in list(needed):
        for package in path.parents:
            if package == root.parent:
                break
            if (package / "__init__.py").is_file():
                needed.add(package / "__init__.py")
    return {p.relative_to(root) for p in needed}


#: The script the wrapper loads (resources/<Id>.py, named in slavemodule.txt).  It
#: is imported once per process: our wrapper (orchestration/build/native) neither
#: re-runs it at each fmi2Instantiate nor drops a reference to its namespace (pythonfmu
#: 0.7.0's own binary does both, docs/c_hosts.md), so the shim needs no Py_IncRef.
SHIM = '''"""pythonfmu entry point of {identifier}; the model is in {package}/."""
from {package}.{role}.{module} import {class_name}  # noqa: F401
'''


def _stage_modules(modules: set[Path], destination: Path, twins: bool = False) -> None:
    """Copy ``modules`` (relative to fmus/) into the package ``destination``; with
    ``twins``, also the compiled twin of each kernel module among them."""
    for relative in sorted(modules):
        path = SOURCES / relative
        (destination / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, destination / relative)
        if twins and kernel_compiler.is_kernel(path):
            twin = kernel_compiler.compile_kernel(kernel_compiler.Kernel(path))  # cached
            shutil.copy2(twin, (destination / relative).with_name(twin.name))


def _check_staged_kernels(package: Path) -> None:
    """Every staged kernel hashes as its source does, so its twin's name still matches
    (a relative import of a module that was not staged would change the hash)."""
    for staged in kernel_compiler.find_kernels(package):
        source = SOURCES / staged.source.relative_to(package)
        if kernel_hash(staged.source) != kernel_hash(source):
            raise RuntimeError(f"staged kernel {staged.source.relative_to(package.parent)} hashes unlike "
                               f"{source.relative_to(REPO)}: a module it imports was not staged")


def build_fmu(spec: FmuSource, destination: Path = DEFAULT_DESTINATION,
              compile_kernels: bool | None = None, wrapper: Path | None = None) -> Path:
    """Stage ``spec``'s sources (and compiled kernels) under a unique package and let
    pythonfmu zip them.  ``compile_kernels`` None: unless ``SUBJUGATOR_KERNELS=python``."""
    if compile_kernels is None:
        compile_kernels = kernel_compiler.compiling_enabled()
    destination.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"{spec.package}_") as staging_dir:
        staging = Path(staging_dir)
        package = staging / spec.package
        _stage_modules(bundled_modules(spec), package, twins=compile_kernels)
        _check_staged_kernels(package)
        shim = staging / f"{spec.model_identifier}.py"
        shim.write_text(SHIM.format(identifier=spec.model_identifier, package=spec.package,
                                    role=spec.role, module=spec.modules[0], class_name=spec.class_name))
        # Zip beside the target, then rename: a reader never sees a half-written FMU.
        target = destination / f"{spec.model_identifier}.fmu"
        partial = staging / target.name
        FmuBuilder.build_FMU(shim, dest=partial, project_files=[package])
        # Our FMI wrapper in place of pythonfmu's binary (binaries/linux64/<id>.so).
        native_wrapper.install(partial, wrapper or native_wrapper.library(WRAPPER_DIRECTORY))
        add_bytecode(partial)     # loading then compiles no Python (orchestration/build/bytecode.py)
        shutil.move(partial, destination / f".{target.name}.partial")
        os.replace(destination / f".{target.name}.partial", target)
        return target


def build_all(destination: Path = DEFAULT_DESTINATION,
              sources: tuple[FmuSource, ...] = FMU_SOURCES,
              compile_kernels: bool | None = None, progress: bool = False,
              fallback: KernelCompileError | None = None) -> list[Path]:
    """Compile every kernel (in parallel, cached), then build each FMU of ``sources``, and
    record which kernels they carry (orchestration/build/record.py).

    A kernel that does not compile fails the build (KernelCompileError).
    ``compile_kernels`` None: unless ``SUBJUGATOR_KERNELS=python``; ``progress``:
    a bar over the FMUs on stderr; ``fallback``: the compile error for which the FMUs
    are built with Python kernels (recorded as its reason), else they were asked for.
    """
    if compile_kernels is None:
        compile_kernels = kernel_compiler.compiling_enabled()
    if compile_kernels:
        kernel_compiler.compile_kernels()
    wrapper = native_wrapper.library(WRAPPER_DIRECTORY)   # once, for every FMU (shipped, or compiled)
    shown = sources
    if progress:
        from tqdm import tqdm
        shown = tqdm(sources, desc="building FMUs", unit=" FMU", file=sys.stderr)
    built = [build_fmu(spec, destination, compile_kernels, wrapper) for spec in shown]
    if compile_kernels:
        write_record(destination, COMPILED, built)
    elif fallback is not None:
        write_record(destination, PYTHON, built, reason=fallback_reason(fallback), timed_out=fallback.timed_out)
    else:
        write_record(destination, PYTHON, built, requested=True,
                     reason="built without compiling the kernels, as asked (--no-compile or SUBJUGATOR_KERNELS=python)")
    return built


def fallback_reason(error: KernelCompileError) -> str:
    """One line for why the kernels did not compile: the last line of the first failed
    kernel's compile log, else the error's first line."""
    for kernel in kernel_compiler.find_kernels():
        line = None if kernel.twin.is_file() else kernel_compiler.last_log_line(kernel.name())
        if line:
            return f"{kernel.name()}: {line}"
    return str(error).splitlines()[0]
