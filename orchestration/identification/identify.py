"""``subjugator identify``: recorded runs in, the vehicle's parameters with 1-sigma out.

Steps: read the runs (records.py: commanded thrusts and sensors only); refuse if a degree
of freedom was not excited (its parameters cannot be told from the data); the
equation-error start (equation_error.py); the output-error refinement with its
covariance (output_error.py); refuse again if a free parameter's 1-sigma exceeds half
its value; then the .ssv (orchestration/ssp/parameter_values.py) and the fit report
(report.py).  No .ssv is written when it refuses.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subjugator.errors import ConfigurationError
from subjugator.fmus.common.vehicle import DOF, NOMINAL
from subjugator.ssp.parameter_values import ParameterValue, write_ssv

from . import equation_error, model, output_error
from .records import Record, read_record

#: The RMS velocity or rate (about zero) below which a degree of freedom counts as not
#: excited: 0.03 m/s and 0.02 rad/s (1.1 deg/s), three to four times what the realistic
#: plant's unmodelled forces alone move it by in closed loop (0.006-0.02 m/s and
#: 0.006-0.008 rad/s in a run that does not excite it).
EXCITATION_THRESHOLD = {"u": 0.03, "v": 0.03, "w": 0.03, "p": 0.02, "q": 0.02, "r": 0.02}
#: A free parameter whose 1-sigma exceeds this share of its value is refused.
MAX_RELATIVE_SIGMA = 0.5
#: Parameters of each degree of freedom.
DOF_PARAMETERS = {d: (f"added_mass_{d}", f"drag_{d}", f"linear_damping_{d}") for d in DOF}


class IdentificationRefused(ConfigurationError):
    """The data cannot identify some parameters; the text names them."""


@dataclass
class Identification:
    records: list[Record]
    fit: output_error.Fit
    fixed: dict[str, float]
    excitation: dict[str, float]


def excitation_levels(records: list[Record]) -> dict[str, float]:
    """Each DOF's RMS measured velocity or rate over the runs' fresh samples."""
    levels = {}
    for d in DOF:
        samples = np.concatenate([r.values[d][r.samples[d]] for r in records])
        levels[d] = float(np.sqrt(np.mean(samples ** 2))) if samples.size else 0.0
    return levels


def check_excitation(records: list[Record], fixed: dict[str, float]) -> dict[str, float]:
    """The excitation levels; IdentificationRefused naming every parameter of a DOF that is
    not excited and not fixed."""
    levels = excitation_levels(records)
    missing = [d for d in DOF if levels[d] < EXCITATION_THRESHOLD[d]
               and not all(p in fixed for p in DOF_PARAMETERS[d])]
    if missing:
        unit = {d: "m/s" if d in "uvw" else "rad/s" for d in DOF}
        why = "; ".join(f"{d}: RMS {levels[d]:.3g} {unit[d]} < {EXCITATION_THRESHOLD[d]:g}" for d in missing)
        names = ", ".join(p for d in missing for p in DOF_PARAMETERS[d] if p not in fixed)
        raise IdentificationRefused(f"no excitation in {', '.join(missing)} ({why}): {names} cannot be identified "
                                    "from these runs; fly an excitation mission in that degree of freedom, or "
                                    "hold them with --fix NAME=VALUE; no .ssv written")
    return levels


def parse_fixes(texts: list[str]) -> dict[str, float]:
    """--fix NAME=VALUE items, each naming a parameter of model.PARAMETERS."""
    fixed = {}
    for text in texts:
        name, _, value = text.partition("=")
        if name not in model.INDEX:
            raise ConfigurationError(f"--fix {text}: no parameter {name!r}; known: {', '.join(model.NAMES)}")
        try:
            fixed[name] = float(value)
        except ValueError:
            raise ConfigurationError(f"--fix {text}: {value!r} is not a number") from None
    return fixed


def identify(runs: list[Path], fixed: dict[str, float] | None = None, deadband: float = 0.0,
             window: float = output_error.DEFAULT_WINDOW_S, block: float = output_error.DEFAULT_BLOCK_S,
             max_nfev: int = 40) -> Identification:
    """Identify from ``runs`` (run folders); IdentificationRefused where the data cannot."""
    result = fit_runs(runs, fixed, deadband, window, block, max_nfev)
    check_determined(result)
    return result


def fit_runs(runs: list[Path], fixed: dict[str, float] | None = None, deadband: float = 0.0,
             window: float = output_error.DEFAULT_WINDOW_S, block: float = output_error.DEFAULT_BLOCK_S,
             max_nfev: int = 40) -> Identification:
    """The fit of ``runs``, refused only for a degree of freedom they do not excite."""
    fixed = dict(fixed or {})
    records = [read_record(r) for r in runs]
    levels = check_excitation(records, fixed)
    theta0 = equation_error.start(records)
    for name, value in fixed.items():
        theta0[model.INDEX[name]] = value
    free = [i for i, name in enumerate(model.NAMES) if name not in fixed]
    fit = output_error.fit(records, theta0, free, window, block, deadband, max_nfev)
    return Identification(records, fit, fixed, levels)


def undetermined(result: Identification) -> list[str]:
    """The free parameters (the CG offsets apart: zero is a value they may have) whose
    1-sigma exceeds MAX_RELATIVE_SIGMA of their estimate."""
    fit = result.fit
    return [model.NAMES[i] for i in fit.free if not model.NAMES[i].startswith("cg_")
            and fit.sigma[i] > MAX_RELATIVE_SIGMA * max(abs(fit.theta[i]), 1e-12)]


def check_determined(result: Identification) -> None:
    """IdentificationRefused naming the parameters the fit left undetermined."""
    loose = undetermined(result)
    if loose:
        raise IdentificationRefused(f"{', '.join(loose)}: 1-sigma above {MAX_RELATIVE_SIGMA:.0%} of the estimate; "
                                    "the runs do not determine them (excite their degree of freedom more, or hold "
                                    "them with --fix NAME=VALUE); no .ssv written")


def parameter_values(result: Identification) -> list[ParameterValue]:
    """The .ssv's parameters: every vehicle parameter (free with its 1-sigma, fixed marked),
    and the rigid mass and inertia it assumed."""
    values = [ParameterValue("mass", NOMINAL.mass, "kg", {"source": "assumed (weighed)"})]
    for axis, inertia in zip("xyz", NOMINAL.inertia):
        values.append(ParameterValue(f"inertia_{axis}", inertia, "kg.m2", {"source": "assumed (physical set)"}))
    for i, parameter in enumerate(model.PARAMETERS):
        value = float(result.fit.theta[i])
        if parameter.name in result.fixed:
            notes = {"source": "fixed (--fix)"}
        else:
            notes = {"sigma": repr(float(result.fit.sigma[i])), "source": "identified"}
        values.append(ParameterValue(parameter.name, value, parameter.unit, notes))
    return values


def write_parameters(result: Identification, path: Path) -> None:
    write_ssv("identified", parameter_values(result), path)
