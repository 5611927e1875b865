"""``usrt-export``: the tail as a MuJoCo model (MJCF), alone or mounted on a robot.

Exit status: 0 on success, 2 for bad input (a parameter or module file, a robot file that
does not parse, a site it does not have); nothing is written then. A tail with cable
friction (``mu_cable > 0``) is written frictionless, with a warning on stderr.
"""

import argparse
import os
import sys
import warnings

from usrt import _core
from usrt.atomic_files import atomic_open
from usrt.control import ActuationModule
from usrt.errors import FrictionIgnoredWarning, InputError
from usrt.export.mjcf import ACTUATOR_CHOICES, mjcf
from usrt.parameter_file import load_parameters


def build_parser():
    p = argparse.ArgumentParser(
        prog="usrt-export",
        description="Write the tail as an MJCF model for MuJoCo: one body per link (pitch then yaw hinge), "
        "sites at the holes, anchors, disks and tip, the cables and extension springs as spatial tendons, "
        "the drives as pull-only position servos on the cables.",
    )
    p.add_argument("--version", action="version", version=f"usrt-export (usrt) {_core.__version__}")
    p.add_argument("--mjcf", required=True, metavar="OUT.xml", help="the model file to write")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--prefix", default="tail_", help="start of every element name (default tail_)")
    p.add_argument("--actuators", choices=ACTUATOR_CHOICES, default="position",
                   help="position: a pull-only position servo per motor on its cable's length (default); none")
    p.add_argument("--module", metavar="FILE.toml",
                   help="actuation module (usrt-run's): which motor drives which cable, spool radius, gear ratio, "
                   "torque limit, slack margin; default six motors")
    p.add_argument("--no-option", action="store_true",
                   help="leave out <option> (gravity along -x, timestep, integrator): for a file that a robot model "
                   "attaches with MJCF <attach>, which keeps the robot's options")
    p.add_argument("--attach", metavar="ROBOT.xml",
                   help="write the robot of this MJCF file with the tail mounted at --site instead")
    p.add_argument("--site", metavar="NAME",
                   help="with --attach: the site the tail's base frame goes on (x up, z pointing out of the robot)")
    return p


def fail(message):
    print(f"usrt-export: error: {message}", file=sys.stderr)
    return 2


def main(argv=None):
    args = build_parser().parse_args(argv)
    if (args.attach is None) != (args.site is None):
        return fail("--attach and --site go together")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FrictionIgnoredWarning)
        code = _export(args)
    said = set()
    for w in caught:
        if not issubclass(w.category, FrictionIgnoredWarning):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        elif str(w.message) not in said:  # attaching builds the tail twice
            said.add(str(w.message))
            print(f"usrt-export: warning: {w.message}", file=sys.stderr)
    return code


def _export(args):
    try:
        params = load_parameters(args.params) if args.params else _core.Parameters()
        module = None
        if args.actuators == "position":
            module = ActuationModule.from_toml(args.module, params.n_segments) if args.module else \
                ActuationModule().validate(params.n_segments)
        if args.attach:
            from usrt.export.attach import attach

            text = attach(args.attach, args.site, args.mjcf, params, args.prefix, args.actuators, module)
        else:
            text = mjcf(params, args.prefix, args.actuators, module, options=not args.no_option)
            _compile_check(text, args.mjcf)
        out_dir = os.path.dirname(os.path.abspath(args.mjcf))
        if not os.path.isdir(out_dir):
            raise InputError(f"{args.mjcf}: the directory {out_dir} does not exist")
    except (InputError, ValueError) as e:
        return fail(str(e))
    except ImportError as e:
        return fail(str(e))
    with atomic_open(args.mjcf) as f:
        f.write(text)
    what = f"the tail on {args.attach} at site {args.site!r}" if args.attach else "the tail"
    print(f"usrt-export: wrote {args.mjcf}: {what}, {params.n_links} links, prefix {args.prefix!r}, "
          f"actuators {args.actuators}.")
    return 0


def _compile_check(text, path):
    """Compile the model when MuJoCo is installed; without it, say that it was not checked."""
    try:
        import mujoco
    except ImportError:
        print(f"usrt-export: note: MuJoCo is not installed, {path} was written without compiling it", file=sys.stderr)
        return
    from usrt.export.passive import suspended

    try:
        with suspended():
            mujoco.MjModel.from_xml_string(text)
    except ValueError as e:
        raise InputError(f"MuJoCo does not compile the tail with these parameters: {str(e).strip()}") from None


if __name__ == "__main__":
    sys.exit(main())
