"""Type stub of the C++ engine (usrt._core)."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str
DEFAULT_K_CP: float

class Parameters:
    field_names: Tuple[str, ...]
    l_j2j: float
    l_h2h0: float
    l_j2d: float
    l_j2c: float
    l_d2j0: float
    r_hl: float
    mass: NDArray[np.float64]
    inertia: NDArray[np.float64]
    g: float
    p1: NDArray[np.float64]
    p2: NDArray[np.float64]
    l_spg0: float
    f_spg0: float
    k_ex: NDArray[np.float64]
    k_cp: NDArray[np.float64]
    c_dmp: NDArray[np.float64]
    beta_lim: float
    k0: float
    c1: float
    kp: float
    kv: float
    tie_off: List[int]
    def __init__(self, **fields: Any) -> None: ...
    @property
    def n_links(self) -> int: ...
    @property
    def n_segments(self) -> int: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def copy(self) -> "Parameters": ...

class StaticOptions:
    tolerance: float
    max_iterations: int
    tension_tolerance: float
    max_step: float
    slack_tolerance: float
    def __init__(self, tolerance: float = 1e-10, max_iterations: int = 50, tension_tolerance: float = 1e-9,
                 max_step: float = 0.25, slack_tolerance: float = 1e-6) -> None: ...

class StaticResult:
    q: NDArray[np.float64]
    T: NDArray[np.float64]
    delta: NDArray[np.float64]
    stretch: NDArray[np.float64]
    pairs: List[int]
    follower_stretch: float
    converged: bool
    physical: bool
    status: str
    iterations: int
    taut_choices: int
    residual: float
    message: str

class StaticTrajectory:
    q: NDArray[np.float64]
    T: NDArray[np.float64]
    pairs: NDArray[np.int32]
    converged: NDArray[np.bool_]
    status: List[str]
    iterations: NDArray[np.int32]
    residual: NDArray[np.float64]
    failed_steps: int
    def __len__(self) -> int: ...

class Tail:
    static_options: StaticOptions
    def __init__(self, params: Parameters = ...) -> None: ...
    @property
    def params(self) -> Parameters: ...
    @property
    def n_links(self) -> int: ...
    @property
    def n_segments(self) -> int: ...
    @property
    def nq(self) -> int: ...
    def kinematics(self, q: ArrayLike) -> Dict[str, NDArray[np.float64]]: ...
    def cable_displacements(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def cable_jacobian(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def cable_jacobian_dot_qdot(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def bias_forces(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def joint_equations(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, T: ArrayLike) -> NDArray[np.float64]: ...
    def static_forces(self, q: ArrayLike, T: ArrayLike) -> NDArray[np.float64]: ...
    def static_stiffness(self, q: ArrayLike, T: ArrayLike) -> NDArray[np.float64]: ...
    def gravity_forces(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def spring_forces(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def damping_forces(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def cable_forces(self, q: ArrayLike, T: ArrayLike) -> NDArray[np.float64]: ...
    def potential_energy(self, q: ArrayLike) -> float: ...
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float: ...
    def energy(self, q: ArrayLike, v: ArrayLike) -> float: ...
    def solve_static(self, delta_des: ArrayLike, q0: Optional[ArrayLike] = None, T0: Optional[ArrayLike] = None,
                     pairs: Optional[Sequence[int]] = None) -> StaticResult: ...
    def solve_unloaded(self, q0: Optional[ArrayLike] = None) -> StaticResult: ...
    def static_trajectory(self, delta_des_seq: ArrayLike, q0: Optional[ArrayLike] = None) -> StaticTrajectory: ...
    def simulate(self, trajectory: Trajectory, t_out: ArrayLike, q0: Optional[ArrayLike] = None,
                 v0: Optional[ArrayLike] = None, options: Optional[SimulationOptions] = None,
                 progress: Optional[Callable[[int, int], Any]] = None) -> SimulationResult: ...
    def simulate_passive(self, q0: ArrayLike, v0: ArrayLike, t_end: float, t_out: Optional[ArrayLike] = None,
                         options: Optional[SimulationOptions] = None) -> SimulationResult: ...

class Trajectory:
    def __init__(self, t: ArrayLike, q_des: Optional[ArrayLike] = None, delta_des: Optional[ArrayLike] = None) -> None: ...
    t_begin: float
    t_end: float
    kind: str

class SimulationOptions:
    def __init__(self, rtol: float = 1e-6, atol: float = 1e-8, max_steps: int = 500000, max_events: int = 10000,
                 tension_tolerance: float = 1e-9, slack_tolerance: float = 1e-9) -> None: ...
    rtol: float
    atol: float
    max_steps: int
    max_events: int
    tension_tolerance: float
    slack_tolerance: float

class SimulationResult:
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    T: NDArray[np.float64]
    delta: NDArray[np.float64]
    pairs: NDArray[np.int64]
    events: List[Dict[str, Any]]
    stats: Dict[str, int]
    partial: bool
    def __len__(self) -> int: ...

def zero_actuation(params: Parameters) -> List[float]: ...

class ElasticPlant:
    def __init__(self, tail: Tail, stiffness: float = 2e4, damping: float = 50.0, toe_tension: float = 1.0,
                 rtol: float = 1e-6, atol: float = 1e-8) -> None: ...
    def reset(self, t0: float, q0: ArrayLike, v0: Optional[ArrayLike] = None, u0: Optional[ArrayLike] = None) -> None: ...
    def advance(self, t1: float, knots: ArrayLike, u: ArrayLike, du: Optional[ArrayLike] = None) -> None: ...
    t: float
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    T: NDArray[np.float64]
    elongations: NDArray[np.float64]
    elastic_energy: float
    stiffness: float
    damping: float
    toe_tension: float
    stats: dict
