"""The design file of ``usrt-sweep``: which designs to try on which trajectories.

```toml
model = "dynamic"                     # kinematic, static or dynamic (default)
trajectories = ["sweep.csv"]          # trajectory files, relative to this file
sampling = "grid"                     # every combination (default), or "random"
# samples = 64                        # random: how many designs
# seed = 1                            # random: the generator's seed (default 0)
# params_file = "params.toml"         # the parameters the fields below change (default the spec's)
# module_file = "module.toml"         # the actuation module they change (default six default motors)
# rtol = 1e-6                         # dynamic model's tolerances
# atol = 1e-8

[parameters]                          # usrt.Parameters fields
mass = [0.06, 0.075, 0.09]            # a list sweeps; a per-link field takes a number for every link,
                                      # or its arrays: k_ex = [[700, 500, 340, 280, 115, 0], [...]]
springs = ["horizontal", "vertical"]  # the extension-spring design (usrt-run --springs)
g = 9.81                              # a single value fixes

[module]                              # fields of every motor (usrt.control Motor) and slack_margin, slack_ramp
spool_radius = [0.008, 0.010]
```

With ``sampling = "random"`` a field may also be a range, ``{ min = 0.06, max = 0.09 }``
(uniform; ``log = true`` for log-uniform), and a list is sampled uniformly. A design is
one choice per field; each runs on every trajectory.
"""

import difflib
import itertools
import math
import os
from dataclasses import dataclass, field, fields as dc_fields
from typing import Dict, List, Optional

import numpy as np

from usrt.errors import InputError
from usrt.toml_file import load_toml

TOP_KEYS = ("model", "trajectories", "sampling", "samples", "seed", "params_file", "module_file", "rtol", "atol",
            "parameters", "module")
SECTIONS = ("parameters", "module")
SPRINGS = "springs"


@dataclass
class Design:
    """A parsed design file: the fixed settings and, per field, its values or range."""

    path: str
    model: str
    trajectories: List[str]
    sampling: str
    samples: Optional[int]
    seed: int
    params: Optional[str]
    module: Optional[str]
    rtol: Optional[float]
    atol: Optional[float]
    # per (section, field): a list of values, or a {"min", "max", "log"} range
    fields: Dict = field(default_factory=dict)

    def designs(self):
        """Every design, a dict {(section, field): value}, in a fixed order."""
        keys = list(self.fields)
        if self.sampling == "grid":
            return [dict(zip(keys, choice)) for choice in itertools.product(*(self.fields[k] for k in keys))]
        rng = np.random.default_rng(self.seed)
        out = []
        for _ in range(self.samples):
            design = {}
            for k in keys:
                spec = self.fields[k]
                if isinstance(spec, dict):
                    lo, hi = spec["min"], spec["max"]
                    u = rng.random()
                    design[k] = float(math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo))) if spec["log"]
                                      else lo + u * (hi - lo))
                else:
                    design[k] = spec[int(rng.integers(len(spec)))]
            out.append(design)
        return out


def _real(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _close(key, allowed):
    close = difflib.get_close_matches(key, allowed, n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def _field_names(section):
    if section == "parameters":
        from usrt import _core

        return list(_core.Parameters.field_names) + [SPRINGS]
    from usrt.control.actuation_module import Motor

    return [f.name for f in dc_fields(Motor) if f.name not in ("name", "segment", "cable", "node_id")] + [
        "slack_margin", "slack_ramp"]


def _values(path, where, value, sampling):
    if isinstance(value, dict):
        if sampling != "random":
            raise InputError(f"{path}: {where}: a range ({{min, max}}) needs sampling = \"random\"; list the values "
                             "for a grid")
        unknown = set(value) - {"min", "max", "log"}
        if unknown:
            raise InputError(f"{path}: {where}: unknown key '{sorted(unknown)[0]}' in the range (min, max, log)")
        lo, hi, log = value.get("min"), value.get("max"), value.get("log", False)
        if not (_real(lo) and _real(hi) and math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InputError(f"{path}: {where}: a range needs finite numbers min < max, got {lo!r}, {hi!r}")
        if not isinstance(log, bool) or (log and lo <= 0):
            raise InputError(f"{path}: {where}: log must be true or false, and a log range needs min > 0")
        return {"min": float(lo), "max": float(hi), "log": log}
    values = value if isinstance(value, list) else [value]
    if not values:
        raise InputError(f"{path}: {where}: an empty list of values")
    return values


def load_design(path):
    """:raises InputError: naming the file and the bad key or value."""
    data = load_toml(path, "design file")
    for key in data:
        if key not in TOP_KEYS:
            raise InputError(f"{path}: unknown key '{key}'{_close(key, list(TOP_KEYS))}")
    here = os.path.dirname(os.path.abspath(path))
    model = data.get("model", "dynamic")
    if model not in ("kinematic", "static", "dynamic"):
        raise InputError(f"{path}: model {model!r}: expected kinematic, static or dynamic")
    trajectories = data.get("trajectories")
    if not isinstance(trajectories, list) or not trajectories or not all(isinstance(t, str) for t in trajectories):
        raise InputError(f"{path}: trajectories: expected a non-empty list of trajectory files")
    trajectories = [os.path.normpath(os.path.join(here, t)) for t in trajectories]
    for t in trajectories:
        if not os.path.isfile(t):
            raise InputError(f"{path}: trajectories: no file {t}")
    sampling = data.get("sampling", "grid")
    if sampling not in ("grid", "random"):
        raise InputError(f"{path}: sampling {sampling!r}: expected \"grid\" or \"random\"")
    samples, seed = data.get("samples"), data.get("seed", 0)
    if sampling == "random":
        if not (isinstance(samples, int) and not isinstance(samples, bool) and samples > 0):
            raise InputError(f"{path}: samples: sampling = \"random\" needs a number of designs > 0, got {samples!r}")
    elif samples is not None:
        raise InputError(f"{path}: samples: only with sampling = \"random\" (a grid takes every combination)")
    if not (isinstance(seed, int) and not isinstance(seed, bool)):
        raise InputError(f"{path}: seed must be a whole number, got {seed!r}")
    files = {}
    for key in ("params_file", "module_file"):
        v = data.get(key)
        if v is not None:
            if not isinstance(v, str):
                raise InputError(f"{path}: {key}: expected a file name")
            files[key] = os.path.normpath(os.path.join(here, v))
    for key in ("rtol", "atol"):
        v = data.get(key)
        if v is not None and not (_real(v) and math.isfinite(v) and v > 0):
            raise InputError(f"{path}: {key} must be a finite number > 0, got {v!r}")
    swept = {}
    for section in SECTIONS:
        table = data.get(section, {})
        if not isinstance(table, dict):
            raise InputError(f"{path}: [{section}] must be a table of fields")
        allowed = _field_names(section)
        for name, value in table.items():
            if name not in allowed:
                other = [s for s in SECTIONS if s != section and name in _field_names(s)]
                hint = f"; it is a field of [{other[0]}]" if other else _close(name, allowed)
                raise InputError(f"{path}: [{section}] unknown field '{name}'{hint}")
            swept[(section, name)] = _values(path, f"[{section}] {name}", value, sampling)
    return Design(path=os.path.abspath(path), model=model, trajectories=trajectories, sampling=sampling,
                  samples=samples, seed=seed, params=files.get("params_file"), module=files.get("module_file"),
                  rtol=data.get("rtol"), atol=data.get("atol"), fields=swept)
