"""Energy-shaping control of a muscular soft arm (Chang et al., CDC 2020), from Python.

The plant (:class:`Rod`), the static design (:mod:`cyberoctopus.design`), the law
(:class:`Controller`) and whole closed-loop runs (:func:`run`) of the Rust stack. SI units
throughout; a state is given on the plant's index spaces (free nodes 1…N, elements 0…N−1).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Tuple, Union

import numpy as np

from . import design
from ._native import (
    ELEMENTS,
    MUSCLES,
    Controller,
    Design,
    DesignError,
    DesignStatus,
    PlantError,
    QpStatus,
    Rod,
    RunError,
    ScenarioError,
    State,
    Step,
)
from ._native import run_file as _run_file
from ._native import run_json as _run_json

__all__ = [
    "ELEMENTS",
    "MUSCLES",
    "Controller",
    "Design",
    "DesignError",
    "DesignStatus",
    "PlantError",
    "QpStatus",
    "Rod",
    "RunError",
    "ScenarioError",
    "State",
    "Step",
    "design",
    "run",
]


def run(
    scenario: Union[str, "os.PathLike[str]", Dict[str, Any]],
) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
    """Runs a scenario in process, as ``harness run --mode in-process`` does, writing nothing.

    ``scenario`` is the path of a scenario TOML file, or a dict with a scenario file's keys
    and tables (``{"duration": 4.0, "phases": [...]}``). Returns ``(series, summary)``:
    ``series`` holds ``timeseries.csv``'s columns as numpy arrays (``t`` in s, ``tip`` of
    shape ``(n, 2)`` in m, ``activations`` of shape ``(n, 12)``, ``error_ratio``,
    ``error_norm`` in N/√m, ``qp_status`` as names, ``qp_iterations``), ``summary`` the
    keys of ``summary.json``. A malformed scenario raises :class:`ScenarioError`, a failed
    run :class:`RunError`.
    """
    if isinstance(scenario, dict):
        try:
            text = json.dumps(scenario, allow_nan=False, default=_plain)
        except (TypeError, ValueError) as e:
            raise ScenarioError(f"malformed scenario: {e}") from None
        series, summary = _run_json(text)
    elif isinstance(scenario, (str, os.PathLike)):
        series, summary = _run_file(os.fspath(scenario))
    else:
        raise TypeError(
            f"`scenario` must be a path or a dict, got {type(scenario).__name__}"
        )
    return series, json.loads(summary)


def _plain(value: Any) -> Any:
    """numpy scalars and arrays in a scenario dict, as the numbers and lists JSON holds."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a scenario value")
