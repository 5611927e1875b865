"""``usrt-firmware-sim``: the simulated actuation module as a standalone device on a CAN
bus, in real time, for a master in another process or on another host::

    ip link add dev vcan0 type vcan && ip link set up vcan0
    usrt-firmware-sim -i socketcan -c vcan0 &
    usrt-run --trajectory examples/sweep.csv --can -i socketcan -c vcan0

Runs until interrupted (or ``--duration``); exit status 2 for bad options or a bus that
cannot be opened.
"""

import argparse
import math
import signal
import sys
import threading

import usrt
from firmware_sim.drive import MotorModel
from firmware_sim.faults import FaultPlan
from firmware_sim.loads import ConstantLoad, SpringLoad
from firmware_sim.module import SimulatedModule
from usrt.control import ActuationModule
from usrt.control.can_bus import add_bus_arguments, bus_config, open_bus
from usrt.errors import InputError


def build_parser():
    p = argparse.ArgumentParser(prog="usrt-firmware-sim", description=__doc__.split("\n\n")[0].replace("``", ""),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"usrt-firmware-sim (usrt) {usrt.__version__}")
    p.add_argument("--module", metavar="FILE.toml",
                   help="actuation module file: node ids and encoder resolution of the drives (default: nodes 1..6)")
    p.add_argument("--load", default="constant:0", metavar="KIND:VALUE",
                   help="cable load on every motor shaft: constant:TORQUE (N m) or spring:STIFFNESS (N m/rad)")
    p.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="inject a fault (repeatable): drop=FRACTION, silent=NODE@T, silent-heartbeat=NODE@T, "
                   "emcy=NODE@T[:overcurrent|following-error], refuse=NODE:STATE, sync-deaf=NODE@T, "
                   "interpolation=NODE:SECONDS, boot=NODE:SECONDS; T in s from start")
    p.add_argument("--seed", type=int, default=0, help="seed of the frame drops")
    p.add_argument("--duration", type=float, metavar="S", help="stop after this many seconds")
    add_bus_arguments(p)
    return p


def parse_load(text):
    kind, _, value = text.partition(":")
    try:
        number = float(value)
    except ValueError:
        number = None
    if kind == "constant" and number is not None:
        return ConstantLoad(number)
    if kind == "spring" and number is not None and number >= 0:
        return SpringLoad(number)
    raise InputError(f"--load {text!r}: expected constant:TORQUE or spring:STIFFNESS (>= 0)")


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
            raise InputError(f"--duration {args.duration:g}: must be a finite time > 0 (s)")
        module = ActuationModule.from_toml(args.module) if args.module else ActuationModule().validate()
        load = parse_load(args.load)
        faults = FaultPlan(seed=args.seed)
        for spec in args.fault:
            faults.add(spec)
        if faults.master_send_errors_at is not None:
            raise InputError("send-errors acts on the master's bus: use usrt-run --sim --sim-fault")
        config = bus_config(module.can, args)
        bus = open_bus(config)
    except InputError as e:
        print(f"usrt-firmware-sim: error: {e}", file=sys.stderr)
        return 2
    if config["interface"] == "virtual":
        print("usrt-firmware-sim: note: the virtual bus reaches only this process; use socketcan (vcan0) for "
              "another process", file=sys.stderr)
    nodes = sorted({m.node_id for m in module.motors})
    axes = {n: max(m.axis for m in module.motors if m.node_id == n) for n in nodes}
    key = lambda m: m.node_id if axes[m.node_id] == 1 else (m.node_id, m.axis)
    sim = SimulatedModule(bus, nodes, motor={key(m): MotorModel(counts_per_rev=m.counts_per_rev) for m in module.motors},
                          loads={key(m): load for m in module.motors}, faults=faults, axes=axes)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *a: stop.set())
    if args.duration is not None:
        threading.Timer(args.duration, stop.set).start()
    print(f"usrt-firmware-sim: drives {', '.join(map(str, nodes))} on {config['interface']}:{config.get('channel')}",
          file=sys.stderr)
    try:
        sim.serve_forever(stop)
    except KeyboardInterrupt:
        pass
    finally:
        sim.shutdown()
        bus.shutdown()
    print("usrt-firmware-sim: " + ", ".join(f"drive {n}: {s}" for n, s in sim.states().items()), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
