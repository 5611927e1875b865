"""Extension-spring design (docs/model.md section 6): choose each joint's k_ex.

Methods:

* ``zero``: the unactuated tail rests straight (closed form).
* ``vertical``: minimise the actuation of a pitch sweep phi_i = -b + 2 b s, theta = 0
  (b = beta_lim, s in [0, 1]), cables 2 and 3 sharing each subsegment's tension.
* ``horizontal``: minimise the actuation of a yaw sweep phi = 0, theta_i = s b, cables
  1 (A) and 2 (B) balancing both rows of each joint.

Each joint's tension is affine in its own stiffness, T_i(s) = a_i(s) + b_i(s) k_i, so
each measure is the square root of a quadratic form in the segment's stiffnesses and
the objective ``sum w sqrt(Q(k))`` is convex. It is minimised per segment by SciPy's
L-BFGS-B with the analytic gradient (bounds k >= 0 when constrained), then polished by
projected Newton steps on the analytic Hessian so that the optimality conditions hold
to round-off.
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np

from usrt import _core
from usrt.blas_threads import small_solves
from usrt.errors import UsrtError

METHODS = ("zero", "vertical", "horizontal")
RULES = ("simpson", "gauss")


class SpringDesignError(UsrtError, ValueError):
    """An optimisation failed or its input is unusable; the message names the segment."""


def zero_actuation(params):
    """Stiffnesses k_ex (n_links,), N/m, at which the unactuated tail rests straight.

    At q = 0 and zero tension every pitch row vanishes: rho_i^T M_ex,i = -rho_i^T M_grv,i.
    Closed form; the k_ex already in ``params`` are ignored.

    :raises ValueError: if a spring has no pitch lever or no extension at q = 0.
    """
    return np.asarray(_core.zero_actuation(params), dtype=float)


def quadrature(points=101, rule="simpson"):
    """Nodes and weights on [0, 1]: composite Simpson (odd ``points`` >= 3) or Gauss-Legendre."""
    if rule not in RULES:
        raise ValueError(f"rule: expected one of {RULES}, got {rule!r}")
    if rule == "simpson":
        if points < 3 or points % 2 == 0:
            raise ValueError(f"points: composite Simpson needs an odd number >= 3, got {points}")
        x = np.linspace(0.0, 1.0, points)
        w = np.ones(points)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        return x, w / (3.0 * (points - 1))
    if points < 1:
        raise ValueError(f"points: expected >= 1, got {points}")
    x, w = np.polynomial.legendre.leggauss(points)
    return 0.5 * (x + 1.0), 0.5 * w


@dataclass
class SpringCheck:
    """Practical fit of one joint's extension spring over its range (docs/model.md section 6)."""

    joint: int
    k: float
    mount: str                 # "above" the joint, or "below" for a negative stiffness
    length_min: float          # m, at phi = +beta_lim (bending towards the spring)
    length_max: float          # m, at phi = -beta_lim
    unloaded_length: float     # m, l_spg0
    extension_range: float     # m, length_max - length_min
    max_extension: float       # m, length_max - l_spg0
    fits_length: bool          # l_spg0 < length_min
    allowed_extension: Optional[float] = None
    fits_extension: Optional[bool] = None  # allowed_extension > extension_range; None if not given

    @property
    def passes(self):
        return self.fits_length and self.fits_extension is not False


@dataclass
class SegmentResult:
    segment: int                      # 1-based
    joints: List[int]                 # 1-based joints of the segment
    magnitude: Dict[str, float]       # per measured cable ("T" vertical; "A", "B" horizontal), N
    difference: Dict[str, float]      # N
    objective: float
    iterations: int = 0
    kkt_residual: float = 0.0         # largest violation of the optimality conditions, N/(N/m)


@dataclass
class SpringDesign:
    method: str
    constrained: bool
    k: np.ndarray                                   # (n_links,) N/m
    segments: List[SegmentResult]
    sigma: np.ndarray                               # (points,) sweep parameter
    tensions: Dict[str, np.ndarray] = field(default_factory=dict)  # cable -> (points, n_links) N
    checks: List[SpringCheck] = field(default_factory=list)
    sweep: str = ""                                 # the sweep the tensions belong to

    def as_dict(self):
        return {
            "method": self.method,
            "constrained": self.constrained,
            "k_ex": self.k.tolist(),
            "segments": [s.__dict__ for s in self.segments],
            "checks": [dict(c.__dict__, passes=c.passes) for c in self.checks],
            "sweep": self.sweep,
        }


def _weights(weights, n_segments, cables):
    """(n_segments, len(cables), 2) array of (magnitude, difference) weights."""
    if weights is None:
        return np.ones((n_segments, len(cables), 2))
    w = np.asarray(weights, dtype=float)
    try:
        if w.ndim == 1 and w.size == 2:
            w = np.broadcast_to(w, (n_segments, len(cables), 2))
        elif w.ndim == 2 and w.shape == (n_segments, 2):
            w = np.broadcast_to(w[:, None, :], (n_segments, len(cables), 2))
        w = np.broadcast_to(w, (n_segments, len(cables), 2)).copy()
    except ValueError:
        raise SpringDesignError(
            f"weights: expected (w_mag, w_diff), ({n_segments}, 2) or ({n_segments}, {len(cables)}, 2) "
            f"values, got shape {np.shape(weights)}"
        ) from None
    if not np.isfinite(w).all() or (w < 0).any():
        raise SpringDesignError("weights: every weight must be finite and >= 0")
    return w


def _sweep(params, method, sigma):
    n, b = params.n_links, params.beta_lim
    q = np.zeros((len(sigma), 2 * n))
    if method == "vertical":
        q[:, :n] = (-b + 2.0 * b * sigma)[:, None]
    else:
        q[:, n:] = (b * sigma)[:, None]
    return q


def _coefficients(tail, method, sigma):
    """a, b of shape (points, n_links, cables) and the cable names."""
    q = _sweep(tail.params, method, sigma)
    try:
        if method == "vertical":
            a, b = _core.prescribed_tensions(tail, q, (2, 3), "pitch_shared")
            return a[:, :, None], b[:, :, None], ["T"]
        a, b = _core.prescribed_tensions(tail, q, (1, 2), "both")
        return a, b, ["A", "B"]
    except ValueError as e:
        raise SpringDesignError(f"{method} sweep: {e}") from None


class _Objective:
    """sum_m w_m sqrt(k^T H_m k + 2 g_m^T k + c_m) over the measures m of one segment."""

    def __init__(self, a, b, wq, weights):
        # a, b: (points, 3 joints, cables); wq: quadrature weights; weights: (cables, 2)
        self.H, self.g, self.c, self.w, self.names = [], [], [], [], []
        J = a.shape[1]
        pairs = [(1, 0), (2, 1), (2, 0)]
        for x in range(a.shape[2]):
            # each measure is (1/3) sum over components v = v0 + V k of the integral of v^2
            mag = [(a[:, i, x], np.outer(b[:, i, x], np.eye(J)[i])) for i in range(J)]
            diff = [(a[:, i, x] - a[:, j, x], np.outer(b[:, i, x], np.eye(J)[i]) - np.outer(b[:, j, x], np.eye(J)[j]))
                    for i, j in pairs if i < J]
            for kind, comps in (("magnitude", mag), ("difference", diff)):
                H = sum(V.T @ (wq[:, None] * V) for _, V in comps) / 3.0
                g = sum(V.T @ (wq * v0) for v0, V in comps) / 3.0
                c = sum(v0 @ (wq * v0) for v0, _ in comps) / 3.0
                self.H.append(H)
                self.g.append(g)
                self.c.append(c)
                self.w.append(weights[x, 0 if kind == "magnitude" else 1])
                self.names.append((x, kind))

    def measures(self, k):
        return np.array([np.sqrt(max(k @ H @ k + 2 * g @ k + c, 0.0)) for H, g, c in zip(self.H, self.g, self.c)])

    def value_and_gradient(self, k):
        f, grad = 0.0, np.zeros_like(k)
        for H, g, c, w in zip(self.H, self.g, self.c, self.w):
            r = np.sqrt(max(k @ H @ k + 2 * g @ k + c, 1e-300))
            f += w * r
            grad += w * (H @ k + g) / r
        return f, grad

    def hessian(self, k):
        Hs = np.zeros((len(k), len(k)))
        for H, g, c, w in zip(self.H, self.g, self.c, self.w):
            r = np.sqrt(max(k @ H @ k + 2 * g @ k + c, 1e-300))
            u = H @ k + g
            Hs += w * (H / r - np.outer(u, u) / r**3)
        return Hs


def _kkt_residual(obj, k, constrained):
    _, grad = obj.value_and_gradient(k)
    if not constrained:
        return float(np.abs(grad).max())
    # free (k > 0): gradient 0; at the bound: gradient >= 0 (and k >= 0 throughout)
    at_bound = k <= 1e-12
    return float(max(np.abs(grad[~at_bound]).max(initial=0.0), (-grad[at_bound]).max(initial=0.0),
                     (-k).max(initial=0.0)))


def _minimise(obj, constrained, segment):
    from scipy.optimize import minimize  # imported here: only the optimisations need SciPy

    n = len(obj.g[0])
    H = sum(obj.H[i] for i, (_, kind) in enumerate(obj.names) if kind == "magnitude")
    g = sum(obj.g[i] for i, (_, kind) in enumerate(obj.names) if kind == "magnitude")
    try:
        k0 = np.linalg.solve(H, -g)  # the magnitude terms' own optimum: a good start
    except np.linalg.LinAlgError:
        raise SpringDesignError(f"segment {segment}: its springs do not change the tensions "
                                "(no lever on the pitch or yaw axis)") from None
    if constrained:
        k0 = np.maximum(k0, 0.0)
    scale = max(1.0, float(np.abs(k0).max()))
    res = minimize(lambda x: obj.value_and_gradient(x * scale)[0],
                   k0 / scale, jac=lambda x: obj.value_and_gradient(x * scale)[1] * scale,
                   method="L-BFGS-B", bounds=[(0.0, None)] * n if constrained else None,
                   options={"maxiter": 1000, "ftol": 1e-15, "gtol": 1e-12})
    k = res.x * scale
    if not np.isfinite(k).all():
        raise SpringDesignError(f"segment {segment}: the optimiser diverged ({res.message})")
    # projected Newton polish on the free stiffnesses
    iterations = res.nit
    for _ in range(30):
        f, grad = obj.value_and_gradient(k)
        free = np.ones(n, bool) if not constrained else ~((k <= 1e-12) & (grad > 0))
        if not free.any() or np.abs(grad[free]).max() < 1e-13 * max(1.0, abs(f)):
            break
        Hf = obj.hessian(k)[np.ix_(free, free)]
        try:
            step = np.zeros(n)
            step[free] = -np.linalg.solve(Hf, grad[free])
        except np.linalg.LinAlgError:
            break
        t = 1.0
        while t > 1e-12:
            trial = k + t * step
            if constrained:
                trial = np.maximum(trial, 0.0)
            if obj.value_and_gradient(trial)[0] <= f + 1e-15 * abs(f):
                break
            t *= 0.5
        k = trial
        iterations += 1
    kkt = _kkt_residual(obj, k, constrained)
    if kkt > 1e-6 * max(1.0, obj.value_and_gradient(k)[0]):
        raise SpringDesignError(f"segment {segment}: the optimisation did not converge "
                                f"(optimality residual {kkt:.3e}; {res.message})")
    return k, iterations, kkt


def spring_checks(params, k, allowed_extension=None):
    """Per joint: shortest and longest spring length over the range, and whether it fits."""
    tail = _core.Tail(params)
    n = params.n_links
    lengths = []
    for sign in (+1.0, -1.0):
        q = np.zeros(2 * n)
        q[:n] = sign * params.beta_lim
        kin = tail.kinematics(q)
        lengths.append(np.linalg.norm(kin["spring_lower"] - kin["spring_upper"], axis=1))
    lmin, lmax = lengths
    checks = []
    for i in range(n):
        ext_range = lmax[i] - lmin[i]
        checks.append(SpringCheck(
            joint=i + 1, k=float(k[i]), mount="below" if k[i] < 0 else "above",
            length_min=float(lmin[i]), length_max=float(lmax[i]), unloaded_length=params.l_spg0,
            extension_range=float(ext_range), max_extension=float(lmax[i] - params.l_spg0),
            fits_length=bool(params.l_spg0 < lmin[i]), allowed_extension=allowed_extension,
            fits_extension=None if allowed_extension is None else bool(allowed_extension > ext_range)))
    return checks


def segment_joints(params):
    """1-based joints of each segment: those of its subsegments."""
    ends = [0] + list(params.tie_off)
    return [list(range(ends[s] + 1, ends[s + 1] + 1)) for s in range(len(ends) - 1)]


def design(params, method, constrained=True, weights=None, points=101, rule="simpson", allowed_extension=None):
    """Choose the extension springs by ``method`` (see the module doc).

    weights: (w_mag, w_diff) for all, an (n_segments, 2) array, or (horizontal) an
    (n_segments, 2 cables, 2) array [segment][cable A, B][mag, diff]. ``points`` and
    ``rule`` set the quadrature over the sweep parameter.

    :raises SpringDesignError: naming the segment whose optimisation failed, or the bad weights.
    :raises ValueError: for bad parameters (naming the field).
    """
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    sigma, wq = quadrature(points, rule)
    joints = segment_joints(params)
    if joints[-1][-1] != params.n_links:
        raise SpringDesignError(f"tie_off: joints {joints[-1][-1] + 1}..{params.n_links} belong to no segment")
    k = np.array(params.k_ex, dtype=float)
    measured = "horizontal" if method == "zero" else method
    if method == "zero":
        k = zero_actuation(params)
    tail = _core.Tail(params)
    a, b, cables = _coefficients(tail, measured, sigma)
    w = _weights(weights, len(joints), cables)

    results = []
    with small_solves():  # a few joints a segment: BLAS threads only spin (usrt.blas_threads)
        for s, js in enumerate(joints):
            idx = [j - 1 for j in js]
            obj = _Objective(a[:, idx], b[:, idx], wq, w[s])
            iterations, kkt = 0, 0.0
            if method != "zero":
                k[idx], iterations, kkt = _minimise(obj, constrained, s + 1)
            m = obj.measures(k[idx])
            results.append(SegmentResult(
                segment=s + 1, joints=js,
                magnitude={cables[x]: float(m[2 * x]) for x in range(len(cables))},
                difference={cables[x]: float(m[2 * x + 1]) for x in range(len(cables))},
                objective=float(obj.value_and_gradient(k[idx])[0]), iterations=iterations, kkt_residual=kkt))
    tensions = {c: a[:, :, x] + b[:, :, x] * k[None, :] for x, c in enumerate(cables)}
    return SpringDesign(method=method, constrained=constrained, k=k, segments=results, sigma=sigma,
                        tensions=tensions, checks=spring_checks(params, k, allowed_extension), sweep=measured)
