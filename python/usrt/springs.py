"""Extension-spring design (MODEL.md section 6)."""

import numpy as np

from usrt import _core


def zero_actuation(params):
    """Stiffnesses k_ex (n_links,), N/m, at which the unactuated tail rests straight.

    At q = 0 and zero tension every pitch row vanishes: rho_i^T M_ex,i = -rho_i^T M_grv,i.
    Closed form; the k_ex already in ``params`` are ignored.

    :raises ValueError: if a spring has no pitch lever or no extension at q = 0.
    """
    return np.asarray(_core.zero_actuation(params), dtype=float)
