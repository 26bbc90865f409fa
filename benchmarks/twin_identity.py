"""Whether two compiled twins of one kernel compute the same bits: an edit that only
changes how Pythran and g++ compile a kernel (export signatures, loop bounds, flags) must
leave every result unchanged.

    python -m benchmarks.twin_identity KERNEL OLD_TWIN NEW_TWIN [--seeds 300]

e.g. ``sliding_law_kernel /tmp/old/sliding_law_kernel_ab6ef4538535.cpython-311-x86_64-linux-gnu.so
fmus/controller/sliding_law_kernel_ef787e6ff72f.cpython-311-x86_64-linux-gnu.so``.  Every
exported function is called on both twins with the cases of
tests/unit/test_kernel_equivalence.py (``_cases``), one draw per seed, each twin on its own
copies of the arrays; the results, the arrays a call writes into and the message of a
refused call must agree byte for byte.  The paper run's pinned hash covers the kernels
that run it; this covers every export of every kernel.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

from subjugator.paths import REPO


def load_twin(path: Path) -> ModuleType:
    """The extension module at ``path``, under the name its file was built with."""
    name = path.name.split(".", 1)[0]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"{path} is not an extension module")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def identical(a, b) -> bool:
    """Same structure, shapes, dtypes and bytes."""
    if isinstance(a, (tuple, list)) or isinstance(b, (tuple, list)):
        return (type(a) is type(b) and len(a) == len(b)
                and all(identical(x, y) for x, y in zip(a, b)))
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def call(twin: ModuleType, function: str, arguments: tuple) -> tuple:
    """(result or the refusal's text, the arguments as the call left them)."""
    copies = tuple(a.copy() if isinstance(a, np.ndarray) else a for a in arguments)
    try:
        result = getattr(twin, function)(*copies)
    except Exception as error:  # a refusal must be the same refusal
        result = f"{type(error).__name__}: {error}"
    return result, copies


def compare(kernel: str, old: ModuleType, new: ModuleType, seeds: int) -> int:
    """The number of calls compared; AssertionError naming the first that differs."""
    sys.path[:0] = [str(REPO / "tests"), str(REPO / "tests" / "unit")]
    import test_kernel_equivalence as equivalence
    count = 0
    for seed in range(seeds):
        for function, arguments in equivalence._cases(kernel, np.random.default_rng(seed)):
            if not identical(call(old, function, arguments), call(new, function, arguments)):
                raise AssertionError(f"{kernel}.{function} differs at seed {seed}")
            count += 1
    return count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.twin_identity", description=__doc__.split("\n")[0])
    parser.add_argument("kernel", help="the kernel's module stem, as test_kernel_equivalence names it")
    parser.add_argument("old", type=Path, help="one twin (.so)")
    parser.add_argument("new", type=Path, help="the other twin (.so)")
    parser.add_argument("--seeds", type=int, default=300, help="draws of every export's case (default 300)")
    args = parser.parse_args(argv)
    count = compare(args.kernel, load_twin(args.old), load_twin(args.new), args.seeds)
    print(f"{args.kernel}: {count} calls, every result bit-identical")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
