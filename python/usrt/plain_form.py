"""Parameters and an actuation module as plain values (dicts of numbers, strings and
lists) and back: the form in which a run travels to a worker process (:mod:`usrt.fan_out`)
and is digested into its key (:mod:`usrt.result_table`)."""

from dataclasses import asdict

import numpy as np


def parameters_fields(params):
    """A Parameters' fields, arrays as lists: ``Parameters(**fields)`` rebuilds it."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in params.to_dict().items()}


def module_fields(module):
    return asdict(module)


def module_from(fields):
    from usrt.control.actuation_module import ActuationModule, CanSettings, Motor

    return ActuationModule(motors=[Motor(**m) for m in fields["motors"]], slack_margin=fields["slack_margin"],
                           slack_ramp=fields["slack_ramp"], can=CanSettings(**fields["can"]))
