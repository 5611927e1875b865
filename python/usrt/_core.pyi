"""
USRT engine: kinematics, loads, mass matrix, the tail on a robot body, statics, inverse statics, spring design, dynamics, the elastic-cable plant, the simulated drives' motor loop.
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['BaseMotion', 'BasePose', 'Body', 'BodyState', 'DEFAULT_K_CP', 'ElasticPlant', 'MotorLoop', 'Parameters', 'ReadOnlyParameters', 'SimulationOptions', 'SimulationResult', 'SingularBalanceError', 'StaticOptions', 'StaticResult', 'StaticTrajectory', 'SyncWindow', 'Tail', 'TaskOptions', 'TaskResult', 'TaskTrajectory', 'TorqueProfile', 'Trajectory', 'prescribed_tensions', 'sundials_version', 'zero_actuation']
class Parameters:
    """
    Physical parameters of a USRT (docs/model.md section 4), SI units, with its defaults.
    
    Every field is a property; assigning one re-validates the whole set and raises
    ValueError naming the field if it is invalid (the object is left unchanged). To change
    the number of links, pass all per-link fields at once: Parameters(mass=..., inertia=...,
    k_ex=..., k_cp=..., c_dmp=..., tie_off=...). Two Parameters are equal when every field
    is; they pickle (multiprocessing, Dask) as their fields.
    """
    __hash__: typing.ClassVar[None] = None
    field_names: typing.ClassVar[tuple] = ('l_j2j', 'l_h2h0', 'l_j2d', 'l_j2c', 'l_d2j0', 'r_hl', 'mass', 'inertia', 'g', 'p1', 'p2', 'l_spg0', 'f_spg0', 'k_ex', 'k_cp', 'c_dmp', 'beta_lim', 'k0', 'c1', 'kp', 'kv', 'mu_cable', 'v_eps', 'tie_off')
    def __copy__(self) -> Parameters:
        ...
    def __deepcopy__(self, arg0: dict) -> Parameters:
        ...
    def __eq__(self, arg0: typing.Any) -> typing.Any:
        """
        Equal when every field is (exactly).
        """
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        """
        Parameters(**fields): the defaults of docs/model.md section 4, overridden by any keyword fields.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def copy(self) -> Parameters:
        """
        A copy, its fields settable.
        """
    def to_dict(self) -> dict:
        """
        All fields as a dict of floats, arrays and lists.
        """
    @property
    def beta_lim(self) -> typing.Any:
        """
        bend angle where the joint stop engages, rad
        """
    @beta_lim.setter
    def beta_lim(self, arg1: typing.Any) -> None:
        ...
    @property
    def c1(self) -> typing.Any:
        """
        joint-stop damping slope, N m s/rad^2
        """
    @c1.setter
    def c1(self, arg1: typing.Any) -> None:
        ...
    @property
    def c_dmp(self) -> typing.Any:
        """
        joint damping per joint, N m s/rad
        """
    @c_dmp.setter
    def c_dmp(self, arg1: typing.Any) -> None:
        ...
    @property
    def f_spg0(self) -> typing.Any:
        """
        extension-spring pretension, N
        """
    @f_spg0.setter
    def f_spg0(self, arg1: typing.Any) -> None:
        ...
    @property
    def g(self) -> typing.Any:
        """
        gravitational acceleration along -e_x, m/s^2
        """
    @g.setter
    def g(self, arg1: typing.Any) -> None:
        ...
    @property
    def inertia(self) -> typing.Any:
        """
        (n_links, 3) principal inertias Ixx, Iyy, Izz about each COM, kg m^2
        """
    @inertia.setter
    def inertia(self, arg1: typing.Any) -> None:
        ...
    @property
    def k0(self) -> typing.Any:
        """
        joint-stop stiffness, N m/rad
        """
    @k0.setter
    def k0(self, arg1: typing.Any) -> None:
        ...
    @property
    def k_cp(self) -> typing.Any:
        """
        compression-spring stiffness per joint, N m/rad
        """
    @k_cp.setter
    def k_cp(self, arg1: typing.Any) -> None:
        ...
    @property
    def k_ex(self) -> typing.Any:
        """
        extension-spring stiffness per joint, N/m
        """
    @k_ex.setter
    def k_ex(self, arg1: typing.Any) -> None:
        ...
    @property
    def kp(self) -> typing.Any:
        """
        constraint stabilisation gain on position, 1/s^2
        """
    @kp.setter
    def kp(self, arg1: typing.Any) -> None:
        ...
    @property
    def kv(self) -> typing.Any:
        """
        constraint stabilisation gain on velocity, 1/s
        """
    @kv.setter
    def kv(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_d2j0(self) -> typing.Any:
        """
        disk 0 centre to joint 1, m
        """
    @l_d2j0.setter
    def l_d2j0(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_h2h0(self) -> typing.Any:
        """
        hole-to-hole distance at q = 0, m
        """
    @l_h2h0.setter
    def l_h2h0(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2c(self) -> typing.Any:
        """
        joint i to link i centre of mass, m
        """
    @l_j2c.setter
    def l_j2c(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2d(self) -> typing.Any:
        """
        joint i to disk i centre, m
        """
    @l_j2d.setter
    def l_j2d(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2j(self) -> typing.Any:
        """
        joint i to joint i+1, m
        """
    @l_j2j.setter
    def l_j2j(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_spg0(self) -> typing.Any:
        """
        extension-spring unloaded length, m
        """
    @l_spg0.setter
    def l_spg0(self, arg1: typing.Any) -> None:
        ...
    @property
    def mass(self) -> typing.Any:
        """
        link masses, kg (their number sets the number of links)
        """
    @mass.setter
    def mass(self, arg1: typing.Any) -> None:
        ...
    @property
    def mu_cable(self) -> typing.Any:
        """
        friction coefficient of the cables in their routing holes (capstan; 0: frictionless)
        """
    @mu_cable.setter
    def mu_cable(self, arg1: typing.Any) -> None:
        ...
    @property
    def n_links(self) -> int:
        ...
    @property
    def n_segments(self) -> int:
        ...
    @property
    def p1(self) -> typing.Any:
        """
        extension-spring anchor on disk i-1 (disk i-1 frame), m
        """
    @p1.setter
    def p1(self, arg1: typing.Any) -> None:
        ...
    @property
    def p2(self) -> typing.Any:
        """
        extension-spring anchor on disk i (disk i frame), m
        """
    @p2.setter
    def p2(self, arg1: typing.Any) -> None:
        ...
    @property
    def r_hl(self) -> typing.Any:
        """
        cable routing-hole radius, m
        """
    @r_hl.setter
    def r_hl(self, arg1: typing.Any) -> None:
        ...
    @property
    def tie_off(self) -> typing.Any:
        """
        disk (1-based) at which each segment's three cables end
        """
    @tie_off.setter
    def tie_off(self, arg1: typing.Any) -> None:
        ...
    @property
    def v_eps(self) -> typing.Any:
        """
        cable speed over which the friction's sliding direction turns (tanh), m/s
        """
    @v_eps.setter
    def v_eps(self, arg1: typing.Any) -> None:
        ...
class ReadOnlyParameters(Parameters):
    """
    Tail.params: the parameters the tail was built from. Its fields cannot be assigned (the
    tail would not see the change); change a copy and build a new tail:
    p = tail.params.copy(); p.g = 0.0; tail = usrt.Tail(p).
    """
    def __getstate__(self: Parameters) -> dict:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    @property
    def beta_lim(self) -> typing.Any:
        """
        bend angle where the joint stop engages, rad
        """
    @beta_lim.setter
    def beta_lim(self, arg1: typing.Any) -> None:
        ...
    @property
    def c1(self) -> typing.Any:
        """
        joint-stop damping slope, N m s/rad^2
        """
    @c1.setter
    def c1(self, arg1: typing.Any) -> None:
        ...
    @property
    def c_dmp(self) -> typing.Any:
        """
        joint damping per joint, N m s/rad
        """
    @c_dmp.setter
    def c_dmp(self, arg1: typing.Any) -> None:
        ...
    @property
    def f_spg0(self) -> typing.Any:
        """
        extension-spring pretension, N
        """
    @f_spg0.setter
    def f_spg0(self, arg1: typing.Any) -> None:
        ...
    @property
    def g(self) -> typing.Any:
        """
        gravitational acceleration along -e_x, m/s^2
        """
    @g.setter
    def g(self, arg1: typing.Any) -> None:
        ...
    @property
    def inertia(self) -> typing.Any:
        """
        (n_links, 3) principal inertias Ixx, Iyy, Izz about each COM, kg m^2
        """
    @inertia.setter
    def inertia(self, arg1: typing.Any) -> None:
        ...
    @property
    def k0(self) -> typing.Any:
        """
        joint-stop stiffness, N m/rad
        """
    @k0.setter
    def k0(self, arg1: typing.Any) -> None:
        ...
    @property
    def k_cp(self) -> typing.Any:
        """
        compression-spring stiffness per joint, N m/rad
        """
    @k_cp.setter
    def k_cp(self, arg1: typing.Any) -> None:
        ...
    @property
    def k_ex(self) -> typing.Any:
        """
        extension-spring stiffness per joint, N/m
        """
    @k_ex.setter
    def k_ex(self, arg1: typing.Any) -> None:
        ...
    @property
    def kp(self) -> typing.Any:
        """
        constraint stabilisation gain on position, 1/s^2
        """
    @kp.setter
    def kp(self, arg1: typing.Any) -> None:
        ...
    @property
    def kv(self) -> typing.Any:
        """
        constraint stabilisation gain on velocity, 1/s
        """
    @kv.setter
    def kv(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_d2j0(self) -> typing.Any:
        """
        disk 0 centre to joint 1, m
        """
    @l_d2j0.setter
    def l_d2j0(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_h2h0(self) -> typing.Any:
        """
        hole-to-hole distance at q = 0, m
        """
    @l_h2h0.setter
    def l_h2h0(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2c(self) -> typing.Any:
        """
        joint i to link i centre of mass, m
        """
    @l_j2c.setter
    def l_j2c(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2d(self) -> typing.Any:
        """
        joint i to disk i centre, m
        """
    @l_j2d.setter
    def l_j2d(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_j2j(self) -> typing.Any:
        """
        joint i to joint i+1, m
        """
    @l_j2j.setter
    def l_j2j(self, arg1: typing.Any) -> None:
        ...
    @property
    def l_spg0(self) -> typing.Any:
        """
        extension-spring unloaded length, m
        """
    @l_spg0.setter
    def l_spg0(self, arg1: typing.Any) -> None:
        ...
    @property
    def mass(self) -> typing.Any:
        """
        link masses, kg (their number sets the number of links)
        """
    @mass.setter
    def mass(self, arg1: typing.Any) -> None:
        ...
    @property
    def mu_cable(self) -> typing.Any:
        """
        friction coefficient of the cables in their routing holes (capstan; 0: frictionless)
        """
    @mu_cable.setter
    def mu_cable(self, arg1: typing.Any) -> None:
        ...
    @property
    def p1(self) -> typing.Any:
        """
        extension-spring anchor on disk i-1 (disk i-1 frame), m
        """
    @p1.setter
    def p1(self, arg1: typing.Any) -> None:
        ...
    @property
    def p2(self) -> typing.Any:
        """
        extension-spring anchor on disk i (disk i frame), m
        """
    @p2.setter
    def p2(self, arg1: typing.Any) -> None:
        ...
    @property
    def r_hl(self) -> typing.Any:
        """
        cable routing-hole radius, m
        """
    @r_hl.setter
    def r_hl(self, arg1: typing.Any) -> None:
        ...
    @property
    def tie_off(self) -> typing.Any:
        """
        disk (1-based) at which each segment's three cables end
        """
    @tie_off.setter
    def tie_off(self, arg1: typing.Any) -> None:
        ...
    @property
    def v_eps(self) -> typing.Any:
        """
        cable speed over which the friction's sliding direction turns (tanh), m/s
        """
    @v_eps.setter
    def v_eps(self, arg1: typing.Any) -> None:
        ...
class Tail:
    """
    A USRT built from Parameters. q is (phi_1..phi_n, theta_1..theta_n), rad; cable
    quantities are [cable j, segment k] arrays of shape (3, n_segments); Jacobian rows are
    ordered cable 1..3 of segment 1, then segment 2 (delta.T.ravel() order).
    """
    static_options: StaticOptions
    task_options: TaskOptions
    def __init__(self, params: Parameters = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def bias_forces(self, q: typing.Any, qd: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        h(q, qd), (nq,), N m: the inertia rows are -(M qdd + h).
        """
    def body_wrench(self, q: typing.Any, v: typing.Any = None, vdot: typing.Any = None, base: typing.Any = None, t: typing.Any = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        The force and moment the tail exerts on the body that carries it (docs/model.md section 8),
        [F_x, F_y, F_z, M_x, M_y, M_z] in N and N m, about o_1 in base axes: (6,) for q (nq,), or
        (n, 6) for q (n, nq). v and vdot (rad/s, rad/s^2; default zero: statics, the weight and its
        moment) are the joint velocities and accelerations. base: a BasePose, or a BaseMotion taken
        at t (s; one time per row of q); default the still, level base.
        """
    def cable_displacements(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        delta (3, n_segments), m: growth of each cable's path (> 0: the motor pays out).
        """
    def cable_forces(self, q: typing.Any, T: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        Cable rows -J^T T (nq,), N m.
        """
    def cable_jacobian(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        J = d delta / d q, (3 n_segments, nq), analytic.
        """
    def cable_jacobian_dot_qdot(self, q: typing.Any, qd: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (dJ/dt) qd, (3 n_segments,), m/s^2: delta'' = J qdd + this.
        """
    def cable_tensions(self, q: typing.Any, T: typing.Any, delta_rate: typing.Any = None) -> dict:
        """
        The tensions along the cables for tie-off tensions T (3, n_segments), N, at shape q and
        cable rates delta_rate (3, n_segments), m/s (None: still cables), with this tail's
        mu_cable. A dict: chords (n_links, 3, n_segments), the tension of each cable in subsegment
        i (row i - 1; NaN beyond the cable's tie-off disk); motor (3, n_segments), the tension the
        motor pulls; wrap_angles (n_links, 3), rad, the bend of cable j through the hole of disk i
        (row i, disk 0 the module); sliding (3, n_segments), -tanh(delta_rate / v_eps).
        Without friction every chord and every motor carries T.
        """
    def damping_forces(self, q: typing.Any, qd: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        Joint and stop damping rows (nq,), N m.
        """
    def energy(self, q: typing.Any, v: typing.Any) -> float:
        """
        Kinetic + gravity + spring + stop potential, J.
        """
    def gravity_forces(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        Gravity rows (nq,), N m.
        """
    def joint_equations(self, q: typing.Any, qd: typing.Any, qdd: typing.Any, T: typing.Any, base: typing.Any = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        Residual of the joint equations (nq,), N m: gravity + springs + damping + stop + cables + inertia, projected on the pitch and yaw axes (rows ordered like q). T (3, n_segments), N. base: the BasePose of a moving or tilted base (default the still, level one): its gravity and motion enter gravity and inertia.
        """
    def kinematics(self, q: typing.Any) -> dict:
        """
        Positions for plotting (global frame, m): joints (n,3), disks (n+1,3) with disk 0 the module, coms (n,3), holes (n+1,3,3) [disk, cable, xyz], rotations (n+1,3,3), pitch_axes and yaw_axes (n,3), spring_lower and spring_upper anchors (n,3).
        """
    def kinetic_energy(self, q: typing.Any, qd: typing.Any) -> float:
        """
        Kinetic energy of the links, J.
        """
    def mass_matrix(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        M(q), (nq, nq), kg m^2: composite-rigid-body algorithm.
        """
    def potential_energy(self, q: typing.Any) -> float:
        """
        Gravity + extension + compression spring + stop potential, J.
        """
    def simulate(self, trajectory: Trajectory, t_out: typing.Any, q0: typing.Any = None, v0: typing.Any = None, options: typing.Any = None, progress: typing.Any = None, base: typing.Any = None, body: typing.Any = None, body_state: typing.Any = None) -> typing.Any:
        """
        Dynamic response to a prescribed Trajectory, output at t_out (within the trajectory).
        Without q0 the run starts from the static solution at t_out[0] at rest (v0 = 0 unless
        given). progress(done, total) is called after each output time. Raises SimulationError
        (with .t, .flag, .partial) if IDA fails.
        
        The tail stands on the fixed, level base unless base (a BaseMotion covering t_out) moves it
        as prescribed, or body (a Body) carries it in flight from body_state (a BodyState; default
        level and at rest at the origin). The static start then sees gravity in the base's
        orientation at t_out[0].
        """
    def simulate_passive(self, q0: typing.Any, v0: typing.Any, t_end: typing.SupportsFloat | typing.SupportsIndex, t_out: typing.Any = None, options: typing.Any = None, base: typing.Any = None, body: typing.Any = None, body_state: typing.Any = None) -> typing.Any:
        """
        The tail without cables from (q0, v0) at t = 0, output at t_out (default 101 times up to t_end); base, body and body_state as in simulate.
        """
    def solve_static(self, delta_des: typing.Any, q0: typing.Any = None, T0: typing.Any = None, taut: typing.Any = None, base: typing.Any = None, delta_rate: typing.Any = None) -> StaticResult:
        """
        Static shape and tensions for prescribed cable displacements delta_des (3, n_segments), m.
        
        Usually two cables of each segment are taut (T >= 0, delta(q) = delta_des) and the
        third follows, paid out to the shape. Without taut, the choices are solved in the
        search order (pairs first, then single cables, then none, summed over the segments): of
        the all-pairs ones ahead of the first with a single cable, the physical one whose
        followers are least stretched is returned; where no pair holds without a pushing cable,
        a segment hangs on one cable or none, its slack cables not stretched
        (delta(q) <= delta_des). With taut (one tuple of cable numbers per
        segment, e.g. ((1, 2), (2, 3)); (3,), () or (1, 2, 3) too) only that choice is solved and
        result.physical says whether it holds.
        q0 (nq,) and T0 (3, n_segments) are the initial guess. base: a still, tilted base (a
        BasePose or BaseMotion.still): statics sees its gravity direction; a base that moves is
        refused (ValueError). delta_rate (3, n_segments), m/s: the commanded cable rates, which set
        the direction of the cables' friction in their holes (mu_cable > 0; None: still cables,
        whose tensions are the frictionless ones).
        """
    def solve_task(self, *, tip: typing.Any = None, directions: typing.Any = None, q0: typing.Any = None, base: typing.Any = None) -> TaskResult:
        """
        Inverse statics (docs/model.md section 9): the static shape, tensions and cable
        displacements whose task quantity meets the target -- tip (3,) m, the last disk's centre,
        or directions (n_segments, 3), the axes z_k = R_end_k e_z of each segment's end disk (unit
        vectors; normalised). Directions fix the shape; a tip leaves one degree of freedom, given to
        the least sum of squared tensions of the taut cables. Every joint stays within its stop
        (beta <= beta_lim): a target out of reach gets the nearest reachable task quantity, with
        reachable False and residual its distance. q0 (nq,) starts from the static shape of its
        cable displacements; without it the solve starts from the workspace samples nearest the
        target and keeps the best answer. base: a still, tilted base (a BasePose or
        BaseMotion.still), as in solve_static: the statics see its gravity direction, and the
        targets are in its frame; a base that moves is refused.
        """
    def solve_unloaded(self, q0: typing.Any = None, base: typing.Any = None) -> StaticResult:
        """
        Equilibrium with all tensions zero: the 2n joint rows in q; base a still, tilted base as in solve_static.
        """
    def spring_forces(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        Extension-spring, compression-spring and stop rows (nq,), N m.
        """
    def static_forces(self, q: typing.Any, T: typing.Any, delta_rate: typing.Any = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        Static joint rows (nq,): gravity + springs + stop - J^T T; with mu_cable > 0 the cables' rows carry the chord tensions at the cable rates delta_rate (3, n_segments), m/s (None: still).
        """
    def static_stiffness(self, q: typing.Any, T: typing.Any, delta_rate: typing.Any = None) -> numpy.typing.NDArray[numpy.float64]:
        """
        d(static_forces)/dq at fixed T and rates, (nq, nq): the Newton Jacobian block.
        """
    def static_trajectory(self, delta_des_seq: typing.Any, q0: typing.Any = None, T0: typing.Any = None, taut: typing.Any = None, base: typing.Any = None, t: typing.Any = None, delta_rate_seq: typing.Any = None) -> StaticTrajectory:
        """
        Static solves along delta_des_seq (steps, 3, n_segments), m. The first step searches the
        taut sets; each later step starts from the previous converged one and changes the set
        where a taut cable would push (it hands over to the slack one) or a slack one would
        stretch. Failed steps are NaN with their status. q0, T0 and taut (the last step of an
        earlier call) continue a trajectory without a new search. base: a still, tilted base, as
        in solve_static. For the cables' friction (mu_cable > 0) each step needs the commanded
        cable rates: with t (steps,), s, they are the time derivative of the C2 cubic interpolant of
        delta_des_seq over t; delta_rate_seq (steps, 3, n_segments), m/s, gives them outright; with
        neither the cables are still.
        """
    def task_trajectory(self, *, tips: typing.Any = None, directions: typing.Any = None, q0: typing.Any = None, base: typing.Any = None) -> TaskTrajectory:
        """
        solve_task along a path: tips (steps, 3) or directions (steps, n_segments, 3). Each step
        starts from the last converged one (its taut cables and stops too), so the shape follows the
        path continuously and the taut sets switch where the tensions ask; a step that does not
        converge from there is solved again from its approach. Failed steps are NaN with their status.
        base: a still, tilted base, as in solve_task.
        """
    def workspace_samples(self, rays: typing.SupportsInt | typing.SupportsIndex, points_per_ray: typing.SupportsInt | typing.SupportsIndex, *, base: typing.Any = None) -> dict:
        """
        Static shapes sampled over the cable displacements up to the stops (docs/model.md section 9):
        the unloaded shape, then per ray (each segment commanded to bend alike along one direction,
        scaled until a joint of the static shape reaches its stop) points_per_ray shapes, the last
        with a joint at beta_lim. A dict of arrays: tip (N, 3) m, q (N, nq), T and delta (N, 3,
        n_segments), taut (per sample), stop (N,) the joint at its stop (0: inside), ray (N,).
        base: a still, tilted base (a BasePose or BaseMotion.still), as in solve_task: the statics
        see its gravity direction and the tips are in its frame. Tail.workspace wraps it.
        """
    @property
    def n_links(self) -> int:
        ...
    @property
    def n_segments(self) -> int:
        ...
    @property
    def nq(self) -> int:
        ...
    @property
    def params(self) -> typing.Any:
        """
        A copy of the parameters, read-only (ReadOnlyParameters): to change one, build a new tail from a changed copy, p = tail.params.copy(); p.g = 0.0; usrt.Tail(p).
        """
class BasePose:
    """
    The base's pose and motion at one instant (docs/model.md section 8): orientation R_b
    (world <- base) as a unit quaternion (w, x, y, z) -- or rpy, the robot's roll, pitch,
    yaw in rad, R_b = Rx(yaw) Ry(pitch) Rz(roll) -- position and velocity of o_1 (m, m/s,
    world axes), and in base axes its acceleration A = R_b^T p_b'' (m/s^2), angular velocity
    Omega (rad/s) and angular acceleration (rad/s^2). All zero (and level) by default.
    """
    def __init__(self, *, orientation: typing.Any = None, rpy: typing.Any = None, position: typing.Any = None, velocity: typing.Any = None, acceleration: typing.Any = None, angular_velocity: typing.Any = None, angular_acceleration: typing.Any = None) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def acceleration(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) m/s^2, A = R_b^T p_b'', base axes
        """
    @property
    def angular_acceleration(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) rad/s^2, base axes
        """
    @property
    def angular_velocity(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) rad/s, Omega, base axes
        """
    @property
    def orientation(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (4,) unit quaternion w, x, y, z of R_b (world <- base)
        """
    @property
    def position(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) m, o_1 in the world
        """
    @property
    def rotation(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, 3) R_b, world <- base
        """
    @property
    def rpy(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) rad, the orientation's roll, pitch, yaw (pitch within +-90 degrees)
        """
    @property
    def velocity(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) m/s, world axes
        """
class BaseMotion:
    """
    A prescribed motion of the base (docs/model.md section 8): samples at t (s, increasing) of
    the position of o_1 (n, 3) m in the world (default: the origin throughout) and the
    orientation, as unit quaternions w, x, y, z (n, 4), sign-continuous, or as roll, pitch,
    yaw (n, 3) rad (see BasePose). Interpolated C4: each position coordinate and each
    quaternion component by a quintic spline, the quaternion projected back onto the unit
    sphere; Omega, Omega' and A are that interpolant's derivatives in closed form (C2).
    Consecutive orientations may differ by at most 90 degrees.
    """
    @staticmethod
    def still(*, rpy: typing.Any = None, orientation: typing.Any = None, position: typing.Any = None) -> BaseMotion:
        """
        A base held still (tilted by rpy or orientation) at any time.
        """
    def __init__(self, t: typing.Any, *, position: typing.Any = None, orientation: typing.Any = None, rpy: typing.Any = None) -> None:
        ...
    def at(self, t: typing.SupportsFloat | typing.SupportsIndex) -> BasePose:
        """
        The BasePose at t (s).
        """
    @property
    def is_still(self) -> bool:
        """
        no rotation and no acceleration (held still, or moving uniformly): what statics takes
        """
    @property
    def t_begin(self) -> float:
        """
        s; -inf for a still base
        """
    @property
    def t_end(self) -> float:
        """
        s; inf for a still base
        """
class Body:
    """
    A rigid body carrying the tail (docs/model.md section 8): mass (kg), inertia (3, 3) about
    its centre of mass in base axes (kg m^2; a (3,) array is the diagonal), com (3,) the
    centre of mass in base axes from o_1 (m).
    """
    def __init__(self, mass: typing.SupportsFloat | typing.SupportsIndex, inertia: typing.Any, com: typing.Any = None) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def com(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def inertia(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def mass(self) -> float:
        ...
class BodyState:
    """
    A floating body's pose and twist, those of the base frame: position of o_1 (m, world),
    orientation (unit quaternion w, x, y, z, or rpy as in BasePose), velocity of o_1 (m/s,
    world axes; MuJoCo's free-joint convention) and angular velocity (rad/s, base axes).
    """
    def __init__(self, *, position: typing.Any = None, orientation: typing.Any = None, rpy: typing.Any = None, velocity: typing.Any = None, angular_velocity: typing.Any = None) -> None:
        ...
    @property
    def angular_velocity(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def orientation(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def position(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def rpy(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) rad, the orientation's roll, pitch, yaw (as BasePose.rpy)
        """
    @property
    def velocity(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class StaticOptions:
    """
    Newton settings of the static solver.
    """
    def __getstate__(self) -> tuple[float, int, float, float, float]:
        ...
    def __init__(self, tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, max_iterations: typing.SupportsInt | typing.SupportsIndex = 50, tension_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09, max_step: typing.SupportsFloat | typing.SupportsIndex = 0.25, slack_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-06) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        """
        Newton iterations per pair choice
        """
    @property
    def max_step(self) -> float:
        """
        rad; largest angle change of one Newton step
        """
    @property
    def slack_tolerance(self) -> float:
        """
        m; a slack cable may be this much longer than commanded
        """
    @property
    def tension_tolerance(self) -> float:
        """
        N; tensions >= -this count as >= 0
        """
    @property
    def tolerance(self) -> float:
        """
        max |residual| (N m joint rows, m cable rows)
        """
class StaticResult:
    """
    Answer of a static solve. q, T and delta are NaN unless converged: an unconverged
    iterate is never returned as an answer; status, residual and message say what happened.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], float, list[int], bool, int, int, int, float, str, bool, numpy.typing.NDArray[numpy.float64], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) cable tensions at the tie-off, N; 0 for slack cables
        """
    @property
    def body_wrench(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) the tail's force (N) and moment (N m) on the base about o_1, base axes: its weight and the weight's moment (docs/model.md section 8); NaN unless converged
        """
    @property
    def converged(self) -> bool:
        ...
    @property
    def delta(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) geometric cable displacements at q, m
        """
    @property
    def follower_stretch(self) -> float:
        """
        m: largest delta(q) - delta_des of a pair's follower (its motor pays out to the shape)
        """
    @property
    def iterations(self) -> int:
        ...
    @property
    def message(self) -> str:
        ...
    @property
    def motor_tensions(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) the tensions the motors pull, N: T through the holes' capstan friction at the commanded rates (T itself when mu_cable = 0)
        """
    @property
    def physical(self) -> bool:
        """
        converged with T >= 0 on the taut cables and the slack ones not stretched
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (nq,) rad
        """
    @property
    def residual(self) -> float:
        """
        max |residual| at the answer (or the best failed attempt)
        """
    @property
    def status(self) -> str:
        ...
    @property
    def stretch(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) delta(q) - delta_des, m: 0 on taut cables, <= 0 on slack ones
        """
    @property
    def taut(self) -> tuple:
        """
        the taut cables of each segment, e.g. ((2, 3), (1, 2)); (1,) one cable, () none; () for the unloaded model
        """
    @property
    def taut_choices(self) -> int:
        """
        combinations of taut sets solved
        """
class StaticTrajectory:
    """
    Per-step answers of Tail.static_trajectory; NaN on failed steps.
    """
    def __getstate__(self) -> tuple[typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"], list[int], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], int, int, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        ...
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, 3, n_segments) N, at the tie-off
        """
    @property
    def body_wrench(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, 6) the tail's force (N) and moment (N m) on the base, as StaticResult.body_wrench
        """
    @property
    def converged(self) -> numpy.typing.NDArray[numpy.bool]:
        ...
    @property
    def failed_steps(self) -> int:
        ...
    @property
    def iterations(self) -> numpy.typing.NDArray[numpy.int32]:
        ...
    @property
    def motor_tensions(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, 3, n_segments) N, at the motors (T when mu_cable = 0)
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, nq) rad
        """
    @property
    def residual(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def status(self) -> list[str]:
        ...
    @property
    def taut(self) -> list:
        """
        per step, the taut cables of each segment as in StaticResult.taut (None on failed steps)
        """
    @property
    def taut_mask(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (steps, n_segments, 3) bool, True where cable j + 1 of segment k + 1 is taut (none on failed steps): taut as an array (usrt.taut_sets)
        """
class TaskOptions:
    """
    Settings of the inverse-statics solver (docs/model.md section 9).
    """
    def __getstate__(self) -> tuple[float, float, int, float, float, float, float, int]:
        ...
    def __init__(self, tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10, optimality_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09, max_iterations: typing.SupportsInt | typing.SupportsIndex = 50, max_step: typing.SupportsFloat | typing.SupportsIndex = 0.25, tension_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09, stop_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-12, reach_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09, max_working_sets: typing.SupportsInt | typing.SupportsIndex = 40) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def max_iterations(self) -> int:
        """
        Newton iterations per working set
        """
    @property
    def max_step(self) -> float:
        """
        rad; largest angle change of one Newton step
        """
    @property
    def max_working_sets(self) -> int:
        """
        working sets tried per solve
        """
    @property
    def optimality_tolerance(self) -> float:
        """
        stationarity, relative to the objective's natural size
        """
    @property
    def reach_tolerance(self) -> float:
        """
        m or rad; a least-squares residual up to this is reachable
        """
    @property
    def stop_tolerance(self) -> float:
        """
        rad; a bend up to beta_lim + this is within
        """
    @property
    def tension_tolerance(self) -> float:
        """
        N; tensions >= -this count as >= 0
        """
    @property
    def tolerance(self) -> float:
        """
        max |row|: N m joint rows, m tip rows, rad direction rows
        """
class TaskResult:
    """
    Answer of Tail.solve_task. A reachable target is met exactly (to tolerance); one out of
    reach gets the nearest reachable task quantity (reachable False, residual its distance:
    m for a tip, rad for directions). q, T and delta are NaN unless converged: a failed solve
    never returns its last iterate.
    """
    def __getstate__(self) -> tuple[int, int, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], list[int], list[int], bool, bool, int, float, float, int, int, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], str]:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) cable tensions, N; 0 for slack cables
        """
    @property
    def converged(self) -> bool:
        """
        an answer: the target, or the nearest reachable task quantity
        """
    @property
    def dT_dtarget(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments, m) d T / d target
        """
    @property
    def ddelta_dtarget(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments, m) d delta / d target
        """
    @property
    def delta(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) cable displacements of the shape, m: the followers paid out to it
        """
    @property
    def directions(self) -> typing.Any:
        """
        (n_segments, 3): the segment-end directions reached (direction targets)
        """
    @property
    def dq_dtarget(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (nq, m) d q / d target: m = 3 (tip) or 3 n_segments (directions, segment by segment; a direction's radial part changes nothing); empty unless converged
        """
    @property
    def effort(self) -> float:
        """
        sum of squared tensions, N^2
        """
    @property
    def iterations(self) -> int:
        ...
    @property
    def kind(self) -> str:
        """
        'tip' or 'directions'
        """
    @property
    def message(self) -> str:
        ...
    @property
    def pairs(self) -> tuple:
        """
        the taut cables of each segment (its tensioned pair, or fewer), e.g. ((2, 3), (1, 2)); taut is the same property, the name StaticResult uses
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (nq,) rad
        """
    @property
    def reachable(self) -> bool:
        ...
    @property
    def residual(self) -> float:
        """
        |tip - target| (m) or sqrt(sum of squared direction angles) (rad)
        """
    @property
    def status(self) -> str:
        """
        converged, unreachable, or why the solve failed
        """
    @property
    def stops(self) -> tuple:
        """
        joints (1..n) held at their stop angle (beta = beta_lim)
        """
    @property
    def taut(self) -> tuple:
        """
        the taut cables of each segment (its tensioned pair, or fewer), e.g. ((2, 3), (1, 2)); taut is the same property, the name StaticResult uses
        """
    @property
    def tip(self) -> typing.Any:
        """
        (3,) m: the tip reached (tip targets)
        """
    @property
    def working_sets(self) -> int:
        """
        working sets (taut sets and stops) solved
        """
class TaskTrajectory:
    """
    Per-step answers of Tail.task_trajectory; NaN on failed steps.
    """
    def __getstate__(self) -> tuple[int, int, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"], list[int], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], int, int]:
        ...
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, 3, n_segments) N
        """
    @property
    def achieved(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the task quantity reached: (steps, 3) tips or (steps, n_segments, 3) directions
        """
    @property
    def converged(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (steps,) bool: an answer (the target or the nearest reachable one)
        """
    @property
    def delta(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, 3, n_segments) m, the followers paid out to the shape
        """
    @property
    def failed_steps(self) -> int:
        ...
    @property
    def iterations(self) -> numpy.typing.NDArray[numpy.int32]:
        ...
    @property
    def kind(self) -> str:
        ...
    @property
    def pairs(self) -> list:
        """
        per step, the taut cables of each segment (None on failed steps); taut is the same property, the name StaticTrajectory uses
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps, nq) rad
        """
    @property
    def reachable(self) -> numpy.typing.NDArray[numpy.bool]:
        ...
    @property
    def residual(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (steps,) m (tips) or rad (directions); NaN on failed steps
        """
    @property
    def status(self) -> list[str]:
        ...
    @property
    def stops(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (steps, n_links) bool: the joints held at their stop
        """
    @property
    def taut(self) -> list:
        """
        per step, the taut cables of each segment (None on failed steps); taut is the same property, the name StaticTrajectory uses
        """
    @property
    def unreachable_steps(self) -> int:
        ...
class SingularBalanceError(ValueError):
    pass
class Trajectory:
    """
    A prescribed motion: samples t (s, strictly increasing) of desired joint angles
    q_des (steps, nq) rad -- mapped to cable displacements by the kinematic model -- or of
    cable displacements delta_des (steps, 3, n_segments) m; interpolated by a C2
    (not-a-knot cubic) spline with analytic derivatives.
    """
    def __getstate__(self) -> tuple[bool, typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"], typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]]:
        ...
    def __init__(self, t: typing.Any, q_des: typing.Any = None, delta_des: typing.Any = None) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def cable_rates(self, tail: Tail, t: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        The commanded cable rates delta_des' (len(t), 3, n_segments), m/s, at times t: J q_des' of the joint angles' interpolant, or the displacements' own derivative.
        """
    def evaluate(self, t: typing.Any) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        The interpolant and its first two time derivatives at t: three (len(t), channels) arrays (q_des, its rate and acceleration; or delta_des, flattened [segment][cable], and its derivatives).
        """
    @property
    def delta_des(self) -> typing.Any:
        """
        (steps, 3, n_segments) m, the samples of a cable-displacement trajectory; None for the other kind
        """
    @property
    def kind(self) -> str:
        ...
    @property
    def q_des(self) -> typing.Any:
        """
        (steps, nq) rad, the samples of a joint-angle trajectory; None for the other kind
        """
    @property
    def t(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        the sample times, s
        """
    @property
    def t_begin(self) -> float:
        ...
    @property
    def t_end(self) -> float:
        ...
class SimulationOptions:
    """
    IDA settings of the dynamic model.
    """
    def __getstate__(self) -> tuple[float, float, int, int, float, float]:
        ...
    def __init__(self, rtol: typing.SupportsFloat | typing.SupportsIndex = 1e-06, atol: typing.SupportsFloat | typing.SupportsIndex = 1e-08, max_steps: typing.SupportsInt | typing.SupportsIndex = 500000, max_events: typing.SupportsInt | typing.SupportsIndex = 10000, tension_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09, slack_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-09) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def atol(self) -> float:
        ...
    @property
    def max_events(self) -> int:
        ...
    @property
    def max_steps(self) -> int:
        """
        IDA steps between two output times
        """
    @property
    def rtol(self) -> float:
        ...
    @property
    def slack_tolerance(self) -> float:
        ...
    @property
    def tension_tolerance(self) -> float:
        ...
class SimulationResult:
    """
    Output of a dynamic run at the requested times: t (N,), q, v and vdot (N, nq), T, motor_tensions
    and delta (N, 3, n_segments; T = 0 on slack cables; T at the tie-off, motor_tensions at the
    motors), taut (per output, the taut cables of each segment as in StaticResult.taut),
    body_wrench (N, 6: the tail's force and moment on the body, as Tail.body_wrench), events (switches), stats. On a moving base or a floating body,
    body_position (N, 3), body_orientation (N, 4; w, x, y, z), body_velocity (N, 3) and
    body_angular_velocity (N, 3) are its pose and twist (BodyState's conventions; None on the
    fixed base). partial is True on the result carried by a SimulationError: only the rows
    reached are present. The arrays are the engine's own buffers, handed over without a copy:
    every access gives the same array (copy it to change it).
    """
    def __getstate__(self) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], typing.Annotated[numpy.typing.NDArray[numpy.int32], "[m, n]"], list, tuple, int, int, bool, numpy.typing.NDArray[numpy.float64], typing.Any, typing.Any, typing.Any, typing.Any, numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        ...
    def __len__(self) -> int:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def body_angular_velocity(self) -> typing.Any:
        """
        (N, 3) rad/s, base axes; None on the fixed base
        """
    @property
    def body_orientation(self) -> typing.Any:
        """
        (N, 4) unit quaternions w, x, y, z of R_b; None on the fixed base
        """
    @property
    def body_position(self) -> typing.Any:
        """
        (N, 3) m, o_1 in the world; None on the fixed base
        """
    @property
    def body_velocity(self) -> typing.Any:
        """
        (N, 3) m/s, of o_1, world axes; None on the fixed base
        """
    @property
    def body_wrench(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (N, 6) [F_b; M_b], N and N m, about o_1 in base axes
        """
    @property
    def delta(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def events(self) -> list:
        """
        switches: dicts of t, segment (1-based), from, to (the segment's taut cables), reason
        """
    @property
    def motor_tensions(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (N, 3, n_segments) N: the tensions the motors pull, T through the holes' capstan friction at the cables' rates (T itself when mu_cable = 0)
        """
    @property
    def partial(self) -> bool:
        ...
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def stats(self) -> dict:
        ...
    @property
    def t(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def taut(self) -> list:
        ...
    @property
    def taut_mask(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (N, n_segments, 3) bool, True where cable j + 1 of segment k + 1 is taut: taut as an array (usrt.taut_sets)
        """
    @property
    def v(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def vdot(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (N, nq) rad/s^2, the joint accelerations
        """
class ElasticPlant:
    """
    The tail behind elastic, unilateral cables: u, the length each motor has paid out (m),
    against delta(q), the displacement the shape asks for. For an elongation e = delta(q) - u,
    T = max(0, k f(e) + c f'(e) e'), with f the linear law e - b/2 past a toe e^2/2b that ends
    at toe_tension (b = 2 toe_tension / k), and T = 0 for e <= 0; the tail obeys the joint
    equations with those tensions, integrated by IDA. As the stiffness grows the cables
    become the displacement constraints of the dynamic model. With the tail's mu_cable > 0, T
    is the tie-off tension, the joints take the chord tensions of the routing holes' friction
    and motor_tensions what the motors pull.
    
    ElasticPlant(tail, stiffness=2e4 N/m, damping=50 N s/m, toe_tension=1 N, rtol=1e-6, atol=1e-8)
    """
    def __init__(self, tail: Tail, stiffness: typing.SupportsFloat | typing.SupportsIndex = 20000.0, damping: typing.SupportsFloat | typing.SupportsIndex = 50.0, toe_tension: typing.SupportsFloat | typing.SupportsIndex = 1.0, rtol: typing.SupportsFloat | typing.SupportsIndex = 1e-06, atol: typing.SupportsFloat | typing.SupportsIndex = 1e-08) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def advance(self, t1: typing.SupportsFloat | typing.SupportsIndex, knots: typing.Any, u: typing.Any, du: typing.Any = None) -> None:
        """
        Integrate to t1 with the paid-out lengths u (knots, 3, n_segments) m between the knots: cubic
        Hermite with the rates du (m/s, same shape), else linear. Raises SimulationError if IDA fails.
        """
    def reset(self, t0: typing.SupportsFloat | typing.SupportsIndex, q0: typing.Any, v0: typing.Any = None, u0: typing.Any = None) -> None:
        """
        Start at t0 from (q0, v0 = 0) with the motors' paid-out lengths u0 (3, n_segments) m, held.
        """
    @property
    def T(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) N, the tie-off tensions
        """
    @property
    def damping(self) -> float:
        ...
    @property
    def elastic_energy(self) -> float:
        """
        J stored in the stretched cables
        """
    @property
    def elongations(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) m, delta(q) - u; negative: slack
        """
    @property
    def motor_tensions(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, n_segments) N, what each motor pulls: T through the routing holes' friction at the cables' rates J(q) v (mu_cable > 0), T itself without friction
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
    @property
    def stats(self) -> dict:
        ...
    @property
    def stiffness(self) -> float:
        ...
    @property
    def t(self) -> float:
        ...
    @property
    def toe_tension(self) -> float:
        ...
    @property
    def v(self) -> numpy.typing.NDArray[numpy.float64]:
        ...
class TorqueProfile:
    """
    A load torque (N m) over module time from samples: linear between them, held outside.
    t_offset is the module time of sample time 0 and may be set once a run starts.
    
    TorqueProfile(t, torque, t_offset=0): t strictly increasing, as many torques, all finite.
    """
    def __init__(self, t: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], torque: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], t_offset: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def at(self, t: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        The torque at module time t.
        """
    @property
    def t(self) -> list[float]:
        """
        the sample times, s
        """
    @property
    def t_offset(self) -> float:
        """
        s, the module time of sample time 0
        """
    @t_offset.setter
    def t_offset(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def torque(self) -> list[float]:
        """
        the samples, N m
        """
class MotorLoop:
    """
    A simulated drive's motor and CSP position loop over the substeps between two calls
    (SI, at the motor shaft): J w' = tau + tau_load(theta, w, t) - b w, tau = clamp(Kp (ref -
    theta) + Kd (r - w) + tau_offset, +-tau_max), semi-implicit at h. ref runs from ref_from
    at ref_rate over the segment's period, then holds at ref_to; r = feed_forward * ref_rate +
    velocity_offset along it, velocity_offset after. In a quick stop the reference speed
    ramps to 0 by quick_stop_decel * h a substep. Out of +-fe_window for longer than
    fe_timeout, the run stops at that substep. Settings, state and inputs are its fields.
    """
    AT_REST: typing.ClassVar[int] = 2
    FOLLOWING_ERROR: typing.ClassVar[int] = 1
    def __init__(self) -> None:
        ...
    def position_counts(self) -> int:
        """
        Position actual (0x6064): theta in counts, rounded half to even.
        """
    def run(self, steps: typing.SupportsInt | typing.SupportsIndex, quick_stop: bool, now: typing.SupportsFloat | typing.SupportsIndex, load: typing.Any) -> int:
        """
        Run `steps` substeps from module time `now` under `load` (a torque, a TorqueProfile or a
        callable (theta, omega, t)); returns the bits FOLLOWING_ERROR and AT_REST.
        """
    def segment(self, target: typing.SupportsFloat | typing.SupportsIndex, tau_offset: typing.SupportsFloat | typing.SupportsIndex, velocity_offset: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        A new CSP segment, from ref_to to target (rad) over the period, with the cycle's offsets.
        """
    def torque_per_mille(self) -> int:
        """
        Torque actual (0x6077): tau per mille of rated_torque, rounded half to even, saturated to 16 bits.
        """
    @property
    def fe_time(self) -> float:
        """
        s out of the following error window
        """
    @fe_time.setter
    def fe_time(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fe_timeout(self) -> float:
        """
        s
        """
    @fe_timeout.setter
    def fe_timeout(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fe_window(self) -> float:
        """
        rad, the following error window
        """
    @fe_window.setter
    def fe_window(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def feed_forward(self) -> float:
        """
        the velocity feed-forward, of the reference's rate
        """
    @feed_forward.setter
    def feed_forward(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def h(self) -> float:
        """
        s, a substep
        """
    @h.setter
    def h(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def inertia(self) -> float:
        """
        kg m^2, J
        """
    @inertia.setter
    def inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kd(self) -> float:
        """
        N m s / rad
        """
    @kd.setter
    def kd(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def kp(self) -> float:
        """
        N m / rad
        """
    @kp.setter
    def kp(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def omega(self) -> float:
        """
        rad/s
        """
    @omega.setter
    def omega(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def period(self) -> float:
        """
        s, the interpolation period
        """
    @period.setter
    def period(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def quick_stop_decel(self) -> float:
        """
        rad/s^2
        """
    @quick_stop_decel.setter
    def quick_stop_decel(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rad_per_count(self) -> float:
        """
        rad, one encoder count
        """
    @rad_per_count.setter
    def rad_per_count(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rated_torque(self) -> float:
        """
        N m, what the torque actual is per mille of
        """
    @rated_torque.setter
    def rated_torque(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ref_from(self) -> float:
        """
        rad, the segment's start
        """
    @ref_from.setter
    def ref_from(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ref_rate(self) -> float:
        """
        rad/s, the reference's speed
        """
    @ref_rate.setter
    def ref_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ref_to(self) -> float:
        """
        rad, the segment's end
        """
    @ref_to.setter
    def ref_to(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def segment_t(self) -> float:
        """
        s into the segment
        """
    @segment_t.setter
    def segment_t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tau(self) -> float:
        """
        N m, the last substep's motor torque
        """
    @tau.setter
    def tau(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tau_max(self) -> float:
        """
        N m
        """
    @tau_max.setter
    def tau_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tau_offset(self) -> float:
        """
        N m
        """
    @tau_offset.setter
    def tau_offset(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def theta(self) -> float:
        """
        rad
        """
    @theta.setter
    def theta(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def velocity_offset(self) -> float:
        """
        rad/s
        """
    @velocity_offset.setter
    def velocity_offset(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def viscous_friction(self) -> float:
        """
        N m s / rad, b
        """
    @viscous_friction.setter
    def viscous_friction(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class SyncWindow:
    """
    How a simulated drive judges the SYNC against its interpolation period: over the last
    SIZE intervals, each on time within TOLERANCE of the period or not. It locks on with most
    of the window on time, or a full window whose median interval is the period; it lets go
    only when none of it is on time and its mean interval is not the period either.
    """
    SIZE: typing.ClassVar[int] = 8
    TOLERANCE: typing.ClassVar[float] = 0.1
    def __init__(self) -> None:
        ...
    def __len__(self) -> int:
        ...
    def clear(self) -> None:
        ...
    def median(self) -> typing.Any:
        """
        s, the upper median of the intervals held; None without any
        """
    def take(self, interval: typing.SupportsFloat | typing.SupportsIndex, period: typing.SupportsFloat | typing.SupportsIndex, synchronised: bool) -> bool:
        """
        One SYNC interval (s) against the period (s): synchronised after it, given whether it was.
        """
    @property
    def full(self) -> bool:
        ...
def prescribed_tensions(tail: Tail, configurations: typing.Any, cables: tuple[typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex], rows: str = 'both') -> tuple:
    """
    Tensions of the simplified prescribed-configuration model (docs/model.md section 6), affine in
    each joint's own extension stiffness: T = a + b k_ex,i.
    
    configurations (N, nq); cables (A, B), 1-based. rows='both': pitch and yaw rows of each
    joint, returns a, b of shape (N, n_links, 2) ([..., 0] cable A, [..., 1] cable B);
    rows='pitch_shared': pitch row only with T_A = T_B = T / 2, returns a, b (N, n_links)
    of the subsegment tension T. Raises SingularBalanceError (a ValueError) naming the
    configuration and joint where the two cables cannot balance the joint.
    """
def zero_actuation(params: Parameters) -> list[float]:
    """
    Extension-spring stiffnesses (n_links,), N/m, at which the unactuated tail rests straight.
    """
DEFAULT_K_CP: float = 2.829231456568421
__version__: str = '0.1.0'
sundials_version: str = '6.4.1'
