"""The simulated six-motor actuation module: one drive per node id on one bus.

Driven in one of two ways, over the same frame handling:

* lockstep -- the caller alternates ``poll()`` (handle every frame waiting on the bus)
  and ``advance(period)`` (run the motors for one cycle of module time); no threads, no
  clocks, so a run is the same every time;
* standalone -- ``serve_forever()`` polls and advances by the wall clock, for a real
  master on a real or virtual bus (``usrt-firmware-sim``).

``serving()`` answers frames from a thread while a master configures the drives over
SDO (canopen's SDO client blocks for each answer); module time stands still meanwhile.
"""

import contextlib
import threading
import time

import canopen

from firmware_sim.clock_network import ClockNetwork
from firmware_sim.drive import SimulatedDrive
from firmware_sim.faults import FaultPlan
from usrt.control.cia402 import object_dictionary

SYNC_COB = 0x80
SDO_REQUEST = 0x600
HEARTBEAT = 0x700


class SimulatedModule:
    """``drives``: one SimulatedDrive an axis, keyed by its node id, or by (node id, axis)
    for the axes of a multi-axis drive (:meth:`key`)."""

    def __init__(self, bus, node_ids=range(1, 7), motor=None, loads=None, faults=None, axes=None):
        """``axes``: axes by node id (default one each: a dual-axis drive is one node, its
        axes CiA 301 logical devices); ``motor``: one MotorModel for all drives, or a dict
        by drive key; ``loads``: a dict of cable loads by drive key; ``faults``: a
        FaultPlan (by node id: a node's faults are both its axes')."""
        self.bus = bus
        self.faults = faults or FaultPlan()
        self.network = ClockNetwork(bus, send_filter=self._may_send)
        self.now = 0.0
        self.axes = {node: (axes or {}).get(node, 1) for node in node_ids}
        self.drives, self._first = {}, {}
        loads = loads or {}
        for node, count in self.axes.items():
            local = canopen.LocalNode(node, object_dictionary(node, count))
            self.network.add_node(local)
            for axis in range(1, count + 1):
                key = self.key(node, axis)
                m = motor.get(key) if isinstance(motor, dict) else motor
                d = SimulatedDrive(node, self.network, m, loads.get(key), self.faults.drives.get(node),
                                   self.faults.rng(node, axis), axis=axis, node=local)
                d.drop_fraction, d.drop_from = self.faults.drop_fraction, self.faults.drop_from
                self.drives[key] = d
                self._first.setdefault(node, d)
        self._drive_list = list(self.drives.values())  # the cycle's loops, without a dict view each time
        self._rpdo = {}
        self._booting = {}  # node -> time.monotonic() its boot-up is due (a boot delay)
        self._bus_epoch = None  # standalone: a frame's timestamp less this is its module time
        for node in self.axes:
            self._reset_node(node)

    def key(self, node, axis=1):
        """The key of a drive in :attr:`drives`: the node id, or (node id, axis) on a
        multi-axis node."""
        return node if self.axes[node] == 1 else (node, axis)

    def drive(self, node, axis=1):
        return self.drives[self.key(node, axis)]

    def _reset_node(self, node):
        first = self._first[node]
        first.reset_communication()  # the node's objects first: its other axes read them again
        for axis in range(2, self.axes[node] + 1):
            self.drive(node, axis).reset_axis()

    def _may_send(self, can_id):
        drive = self._first.get(can_id & 0x7F)
        return drive.may_send(can_id) if drive is not None else True

    def _no_sdo(self, node):
        """NMT STOPPED (CiA 301: only NMT and the heartbeat) or still booting."""
        d = self._first.get(node)
        return d is not None and d.node.nmt.state in ("STOPPED", "INITIALISING")

    def _after_nmt(self):
        self._rpdo = {}
        for node, first in self._first.items():
            if first.node.nmt.state == "INITIALISING":
                if first.faults.boot_delay_s > 0:  # boots later, on the wall clock (poll() sees to it)
                    self._booting[node] = time.monotonic() + first.faults.boot_delay_s
                else:
                    self._reset_node(node)
        for d in self.drives.values():
            if d.operational:
                d.layout()
                self._rpdo[d.rpdo_cob] = d.on_rpdo
                if d.velocity_cob is not None:
                    self._rpdo[d.velocity_cob] = d.on_velocity_rpdo

    def _boot_due(self):
        now = time.monotonic()
        for node, due in list(self._booting.items()):
            if now >= due:
                del self._booting[node]
                self._reset_node(node)

    def handle(self, msg):
        if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
            return  # none is a frame of the protocol (an error frame's identifier is its class: 0x080 a bus error)
        cid = msg.arbitration_id
        rpdo = self._rpdo.get(cid)
        if rpdo is not None:  # the most frequent frame first, with one look-up: the drive's handler
            rpdo(msg.data)
        elif cid == SYNC_COB:
            at = self.now if self._bus_epoch is None else msg.timestamp - self._bus_epoch
            for d in self._drive_list:
                d.on_sync(at)
        elif HEARTBEAT < cid <= HEARTBEAT + 0x7F:  # another node's heartbeat: the consumers' (0x1016)
            at = self.now if self._bus_epoch is None else msg.timestamp - self._bus_epoch
            for d in self._drive_list:
                d.on_heartbeat(cid - HEARTBEAT, at)
        elif SDO_REQUEST < cid <= SDO_REQUEST + 0x7F and self._no_sdo(cid - SDO_REQUEST):
            pass
        else:
            self.network.notify(cid, msg.data, msg.timestamp)
            if cid == 0:
                self._after_nmt()

    def poll(self, timeout=0.0):
        """Handle every frame waiting on the bus (the first waits up to ``timeout`` s)."""
        if self._booting:
            self._boot_due()
        recv, handle = self.bus.recv, self.handle
        msg = recv(timeout)
        while msg is not None:
            handle(msg)
            msg = recv(0.0)

    def advance(self, dt):
        """Run every drive for dt seconds of module time; heartbeats fall due."""
        self.now += dt
        for d in self._drive_list:
            d.advance(dt)
        self.network.advance_to(self.now)

    @contextlib.contextmanager
    def serving(self):
        stop = threading.Event()

        def answer():
            while not stop.is_set():
                self.poll(0.002)

        thread = threading.Thread(target=answer, name="firmware-sim", daemon=True)
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()
            self.poll()

    def serve_forever(self, stop=None, clock=time.monotonic):
        """Real time: handle frames as they come and advance by the clock, until ``stop``
        (a threading.Event) is set."""
        stop = stop or threading.Event()
        last = clock()
        self.time_by_bus()
        while not stop.is_set():
            self.poll(0.0005)
            now = clock()
            self.advance(now - last)
            last = now

    def time_by_bus(self):
        """From now on the drives time each SYNC by its arrival on the bus (its timestamp),
        not by the module time at which a poll got to it: for a module on the wall clock,
        standalone or stepped by the real-time runner."""
        self._bus_epoch = time.time() - self.now

    def states(self):
        return {node: d.sm.state for node, d in self.drives.items()}

    def shutdown(self):
        for d in self._first.values():
            d.node.nmt.stop_heartbeat()
