"""Parameter overrides from a TOML file: top-level keys are ``usrt.Parameters`` fields
(``k_ex = [700.8, ...]``, ``g = 0.0``); unknown keys are errors naming the closest field."""

import difflib

from usrt import _core
from usrt.errors import ParameterFileError
from usrt.toml_file import load_toml


def load_parameters(path, base=None):
    """Parameters from the spec defaults (or ``base``) with the file's overrides.

    :raises ParameterFileError: unreadable file, TOML syntax, unknown key or invalid value.
    """
    data = load_toml(path, "parameter file", ParameterFileError)
    fields = _core.Parameters.field_names
    for key in data:
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ParameterFileError(f"{path}: unknown parameter '{key}'{hint}")
    merged = dict(base.to_dict()) if base is not None else {}
    merged.update(data)
    try:
        return _core.Parameters(**merged)
    except ValueError as e:
        raise ParameterFileError(f"{path}: {e}") from None
