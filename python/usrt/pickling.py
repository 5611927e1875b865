"""Pickling of the engine's parameters (multiprocessing, Dask): a Parameters object
travels as its fields. ``usrt.Tail`` pickles through its own ``__reduce__``."""

import copyreg

from usrt import _core


def _rebuild_parameters(fields):
    return _core.Parameters(**fields)


def _reduce_parameters(p):
    return _rebuild_parameters, (p.to_dict(),)


copyreg.pickle(_core.Parameters, _reduce_parameters)
