"""The in-silico study (docs/experiment.md): run it from a YAML file or a dict, get the summary.

The same runner as ``frdac experiment``: every run deterministic, outputs written atomically into
``out`` (summary.json, runs/, config.yaml), a non-empty ``out`` refused unless ``force``.
"""
import json as _json
import os as _os

from ._core import study as _m

welch_t_test = _m.welch_t_test

__all__ = ["run", "validate", "default_config_yaml", "default_config", "welch_t_test"]


def _text_of(config):
    if config is None:
        return "{}", "<defaults>"
    if isinstance(config, dict):
        # JSON is YAML: the dict reaches the same parser (and the same errors) as a file.
        try:
            return _json.dumps(config, allow_nan=False), "<dict>"
        except (TypeError, ValueError) as e:
            raise ValueError(f"config: not representable as YAML: {e}") from None
    if isinstance(config, (str, _os.PathLike)):
        path = _os.fspath(config)
        return _m.read_config_text(path), path
    raise ValueError(f"config: expected a path, a dict or None, got {type(config).__name__}")


def validate(config=None):
    """Parses and validates a config (path, dict or None = defaults); returns it as full YAML text.
    Raises ValueError with the C++ message for an unknown key, a wrong type or an invalid value."""
    text, origin = _text_of(config)
    return _m._validate_yaml(text, origin)


def run(config=None, out="results/python-study", jobs=1, force=False):
    """Runs the study of ``config`` (a YAML path, a dict of keys over the defaults, or None) into the
    directory ``out`` with ``jobs`` worker threads and returns summary.json as a dict. Its
    ``failures`` list is non-empty when a run failed (the caller decides; nothing is hidden)."""
    if not isinstance(jobs, int) or jobs < 1:
        raise ValueError("jobs must be an int >= 1")
    text, origin = _text_of(config)
    return _json.loads(_m._run_yaml(text, origin, _os.fspath(out), jobs, bool(force)))


def default_config_yaml():
    """The default study config, every key, as YAML text."""
    return _m.default_config_yaml()


def default_config():
    """The default study config as a dict (needs python3-yaml)."""
    import yaml
    return yaml.safe_load(_m.default_config_yaml())
