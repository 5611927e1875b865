"""Exceptions raised by usrt's Python layer.

``ValueError`` from the engine (bad shapes, non-finite values, bad parameters) stays a
``ValueError``; the classes below subclass it where the error is about input.
"""


class UsrtError(Exception):
    """Base of usrt's own exceptions."""


class InputError(UsrtError, ValueError):
    """A file or option given by the user is malformed; the message names where."""


class TrajectoryError(InputError):
    """A trajectory file is malformed: the message reads ``file:line: column = value ...``."""


class ParameterFileError(InputError):
    """A parameter file has an unknown key or an invalid value."""


class SolverError(UsrtError):
    """A numerical solve failed; ``status`` and ``residual`` say how."""

    def __init__(self, message, status=None, residual=None):
        super().__init__(message)
        self.status = status
        self.residual = residual


class SimulationError(SolverError, RuntimeError):
    """A dynamic run failed: ``t`` is the time reached, ``flag`` IDA's flag name (or the
    switching failure), ``partial`` the SimulationResult up to there (``partial.partial``
    is True)."""

    def __init__(self, message, t=None, flag=None, partial=None):
        super().__init__(message, status=flag)
        self.t = t
        self.flag = flag
        self.partial = partial


class FrictionIgnoredWarning(UserWarning):
    """A path that has no cable friction was given a tail with ``mu_cable > 0`` and answers
    for the frictionless one (the MuJoCo export: spatial tendons slide without friction)."""


class ControlError(UsrtError):
    """The control layer could not run the actuation module."""


class BringUpError(ControlError):
    """A drive did not come up: no boot-up, an SDO failure, a wrong device or encoder;
    ``node`` is its node id (None for the whole bus)."""

    def __init__(self, message, node=None):
        super().__init__(message)
        self.node = node


class DriveFault(ControlError):
    """The controller quick-stopped the module: ``node`` and ``motor`` name the drive
    (None for the bus), ``reason`` says why, ``cycle`` and ``t`` when it was detected."""

    def __init__(self, reason, node=None, motor=None, cycle=None, t=None):
        where = f"drive {node} ({motor})" if node is not None else "the bus"
        super().__init__(f"{where}: {reason} (cycle {cycle}, t = {t:.4f} s)" if cycle is not None
                         else f"{where}: {reason}")
        self.reason, self.node, self.motor, self.cycle, self.t = reason, node, motor, cycle, t


class Interrupted(ControlError):
    """The run was stopped from outside -- a signal (``signal``: SIGINT, SIGTERM, SIGHUP,
    SIGQUIT) or an exception in the cycle loop -- and the controller quick-stopped and disabled every drive;
    ``cycle`` and ``t`` say when, ``phase`` in which phase (``node`` and ``motor`` are
    None: no drive is to blame)."""

    node = motor = None

    def __init__(self, reason, signal=None, cycle=None, t=None, phase=None, sent=True):
        """``sent``: False when it came before the first frame (nothing to stop)."""
        when = f" at cycle {cycle} (t = {t:.4f} s, {phase})" if cycle is not None else \
            (f" during the {phase}" if phase else "")
        outcome = "every drive stopped and disabled" if sent else "nothing was sent"
        super().__init__(f"interrupted by {reason}{when}: {outcome}")
        self.reason, self.signal, self.cycle, self.t, self.phase = reason, signal, cycle, t, phase
