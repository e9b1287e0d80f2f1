"""The in-silico study (docs/experiment.md): run it from a YAML file or a dict, get the summary."""
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["run", "validate", "default_config_yaml", "default_config", "welch_t_test"]

def validate(config: str | os.PathLike[str] | dict[str, Any] | None = None) -> str:
    """Validates a config (YAML path, dict or None = defaults); returns it as full YAML text."""

def run(
    config: str | os.PathLike[str] | dict[str, Any] | None = None,
    out: str | os.PathLike[str] = "results/python-study",
    jobs: int = 1,
    force: bool = False,
) -> dict[str, Any]:
    """Runs the study into `out` with `jobs` threads; returns summary.json as a dict."""

def default_config_yaml() -> str:
    """The default study config, every key, as YAML text."""

def default_config() -> dict[str, Any]:
    """The default study config as a dict (needs python3-yaml)."""

def welch_t_test(
    a: Sequence[float] | NDArray[np.floating[Any]], b: Sequence[float] | NDArray[np.floating[Any]]
) -> dict[str, Any]:
    """Welch t-test of samples a (n1,) - b (n2,): {status, t, df, p, mean1, mean2, ci95, label}."""
