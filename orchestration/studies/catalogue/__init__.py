"""The project's studies, one module each: every module of this package (but those
whose name starts with "_") defines ``STUDY``, a Study (orchestration/studies/study.py),
and is found here by its name, so that adding a study is adding its module.
"""
from __future__ import annotations

import difflib
import importlib
import pkgutil

from subjugator.errors import ConfigurationError

from ..study import Study


def studies() -> dict[str, Study]:
    """Every study of the catalogue by name, in name order."""
    found: dict[str, tuple[Study, str]] = {}
    for module in pkgutil.iter_modules(__path__):
        if module.name.startswith("_"):
            continue
        study = importlib.import_module(f"{__name__}.{module.name}").STUDY
        if study.name in found:
            raise ConfigurationError(f"study {study.name}: defined by both {found[study.name][1]} and {module.name}")
        found[study.name] = (study, module.name)
    return {name: found[name][0] for name in sorted(found)}


def find(name: str) -> Study:
    """The study called ``name``; an unknown name is one line with the closest one."""
    known = studies()
    if name in known:
        return known[name]
    closest = difflib.get_close_matches(name, list(known), n=1, cutoff=0.5)
    hint = f"; did you mean {closest[0]!r}?" if closest else ""
    raise ConfigurationError(f"no study {name!r}{hint} (subjugator study --list names them all)")
