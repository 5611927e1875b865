"""Interoperability both ways. A stock CANopen master -- canopen's own BaseNode402 with
its stock methods, commanding by SDO as commissioning tools and SDO-polling masters do --
brings a simulated drive to OPERATION ENABLED in cyclic synchronous position mode. And
the project's controller brings up and streams to a drive it did not write: a minimal
CiA 402 responder written here from the standard (its own object dictionary, state
machine, statusword and PDO mapping), on canopen's LocalNode."""

import math
import os
import time

import can
import canopen
import numpy as np
import pytest
from canopen import objectdictionary as od

from usrt.control import ActuationModule, Phase
from usrt.control.streaming import StreamRun

from helpers import RT_PRIORITY
from hil_rig import await_sync_lock, smooth_move


def test_canopen_basenode402_enables_a_simulated_drive_in_csp(stock_master):
    sim, node, network = stock_master
    # commissioning by SDO: the PDOs off, so that controlword and statusword go by SDO
    node.nmt.state = "PRE-OPERATIONAL"
    node.tpdo.read()
    node.rpdo.read()
    node.tpdo[1].enabled = node.rpdo[1].enabled = False
    node.tpdo.save()
    node.rpdo.save()
    node.setup_402_state_machine()
    node.sdo[0x60C2][1].raw, node.sdo[0x60C2][2].raw = 10, -3  # 10 ms
    node.op_mode = "CYCLIC SYNCHRONOUS POSITION"
    network.sync.start(0.010)  # CSP enables only with SYNC at the interpolation period
    drive = sim.drives[1]
    assert await_sync_lock(drive)
    node.state = "OPERATION ENABLED"
    assert drive.sm.state == "OPERATION ENABLED" and drive.energised
    assert node.op_mode == "CYCLIC SYNCHRONOUS POSITION" and drive.mode == 8
    assert node.statusword & (1 << 12)  # CSP: the target position is followed
    node.state = "SWITCH ON DISABLED"
    assert drive.sm.state == "SWITCH ON DISABLED" and not drive.energised


# --- a CiA 402 drive from the standard, not from this project --------------------------

U8, I8, U16, I16, U32, I32 = od.UNSIGNED8, od.INTEGER8, od.UNSIGNED16, od.INTEGER16, od.UNSIGNED32, od.INTEGER32


def variable(index, name, kind, default=0, sub=0, access="rw"):
    v = od.ODVariable(name, index, sub)
    v.data_type, v.access_type, v.default, v.pdo_mappable = kind, access, default, True
    return v


def record(index, name, members):
    r = od.ODRecord(name, index)
    for sub, (member, kind, default) in enumerate(members):
        r.add_member(variable(index, member, kind, default, sub))
    return r


def responder_dictionary(node_id):
    d = od.ObjectDictionary()
    for index, name, kind, default in [
        (0x1000, "device type", U32, 0x00020192), (0x1001, "error register", U8, 0), (0x1006, "cycle period", U32, 0),
        (0x1017, "heartbeat time", U16, 0), (0x6040, "controlword", U16, 0), (0x6041, "statusword", U16, 0),
        (0x605A, "quick stop option", I16, 2), (0x6060, "modes of operation", I8, 0),
        (0x6061, "modes of operation display", I8, 0), (0x6064, "position actual", I32, 0),
        (0x6065, "following error window", U32, 0), (0x6066, "following error time out", U16, 0),
        (0x6072, "max torque", U16, 1000), (0x6076, "motor rated torque", U32, 1000), (0x6077, "torque actual", I16, 0),
        (0x607A, "target position", I32, 0), (0x6085, "quick stop deceleration", U32, 0),
        (0x60B2, "torque offset", I16, 0), (0x6502, "supported drive modes", U32, 1 << 7)]:
        d.add_object(variable(index, name, kind, default))
    d.add_object(record(0x608F, "position encoder resolution", [("count", U8, 2), ("increments", U32, 4096),
                                                                  ("revolutions", U32, 1)]))
    d.add_object(record(0x60C2, "interpolation time period", [("count", U8, 2), ("value", U8, 1), ("index", I8, -3)]))
    for base, cob in ((0x1400, 0x200), (0x1800, 0x180)):
        d.add_object(record(base, "communication", [("count", U8, 2), ("COB-ID", U32, cob + node_id),
                                                   ("transmission type", U8, 0xFF)]))
        d.add_object(record(base + 0x200, "mapping", [("count", U8, 0)] + [(f"object {k}", U32, 0) for k in range(1, 9)]))
    return d


# CiA 402 statusword of each state (bits 0-3, 5, 6) and the commanded transitions
STATUS = {"SWITCH ON DISABLED": 0x40, "READY TO SWITCH ON": 0x21, "SWITCHED ON": 0x23, "OPERATION ENABLED": 0x27,
          "QUICK STOP ACTIVE": 0x07, "FAULT": 0x08}


def command(cw):
    if cw & 0x02 == 0:
        return "disable voltage"
    if cw & 0x06 == 0x02:
        return "quick stop"
    if cw & 0x07 == 0x06:
        return "shutdown"
    return "switch on" if cw & 0x0F == 0x07 else "enable operation" if cw & 0x0F == 0x0F else None


NEXT = {("SWITCH ON DISABLED", "shutdown"): "READY TO SWITCH ON", ("READY TO SWITCH ON", "switch on"): "SWITCHED ON",
        ("SWITCHED ON", "enable operation"): "OPERATION ENABLED", ("OPERATION ENABLED", "switch on"): "SWITCHED ON",
        ("SWITCHED ON", "shutdown"): "READY TO SWITCH ON", ("OPERATION ENABLED", "shutdown"): "READY TO SWITCH ON",
        ("OPERATION ENABLED", "quick stop"): "QUICK STOP ACTIVE", ("QUICK STOP ACTIVE", "enable operation"):
        "OPERATION ENABLED"}
for _state in ("READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED", "QUICK STOP ACTIVE"):
    NEXT[(_state, "disable voltage")] = "SWITCH ON DISABLED"
for _state in ("READY TO SWITCH ON", "SWITCHED ON"):
    NEXT[(_state, "quick stop")] = "SWITCH ON DISABLED"


class Responder:
    """An ideal CSP drive: on SYNC it is at the target of the SYNC before, sends that in its
    TPDO, then applies the last RPDO; a quick stop halts it at once, bit 10 set; NMT reset
    sends the boot-up."""

    def __init__(self, network, node_id):
        self.node = canopen.LocalNode(node_id, responder_dictionary(node_id))
        network.add_node(self.node)
        self.state, self.position, self.torque, self.target, self.rpdo = "SWITCH ON DISABLED", 0, 0, 0, None
        self.applied = []  # (SYNC count, target) of each SYNC in OPERATION ENABLED
        self.syncs = 0
        self.sync_delays = []  # s from each SYNC going out to this responder answering it
        self.node.add_read_callback(self.read)
        self.node.add_write_callback(self.write)
        network.subscribe(0, self.on_nmt)
        network.subscribe(0x80, self.on_sync)
        network.subscribe(0x200 + node_id, self.on_rpdo)

    def read(self, index, subindex, od):
        values = {0x6041: self.statusword(), 0x6064: self.position, 0x6077: self.torque, 0x6061: self.mode()}
        return values.get(index) if subindex == 0 else None

    def write(self, index, subindex, od, data):
        if index == 0x6040:
            self.control(int.from_bytes(data, "little"))

    def mode(self):
        return self.node.data_store.get(0x6060, {}).get(0, b"\0")[0]

    def statusword(self):
        word = STATUS[self.state] | (1 << 9)
        if self.state not in ("SWITCH ON DISABLED", "FAULT"):
            word |= 1 << 4  # voltage enabled
        if self.state == "QUICK STOP ACTIVE":
            word |= 1 << 10  # halted at once: at rest
        if self.state == "OPERATION ENABLED" and self.mode() == 8:
            word |= 1 << 12
        return word

    def control(self, cw):
        state = NEXT.get((self.state, command(cw)), self.state)
        if state == "OPERATION ENABLED" and self.state != state:
            self.target = self.position
        self.state = state

    def on_nmt(self, can_id, data, timestamp):
        if self.node.nmt.state == "INITIALISING":
            self.node.nmt.send_command(0x82)  # the boot-up
            self.node.nmt.send_command(0x80)

    def on_rpdo(self, can_id, data, timestamp):
        if self.node.nmt.state == "OPERATIONAL":
            self.rpdo = bytes(data)

    def mapping(self, base):
        """(index, subindex, bytes) of each mapped object, from the mapping record."""
        store = self.node.data_store.get(base, {})
        count = store.get(0, b"\0")[0]
        entries = [int.from_bytes(store[k], "little") for k in range(1, count + 1)]
        return [(e >> 16, (e >> 8) & 0xFF, (e & 0xFF) // 8) for e in entries]

    def on_sync(self, can_id, data, timestamp):
        if self.node.nmt.state != "OPERATIONAL":
            return
        self.syncs += 1
        self.sync_delays.append(time.time() - timestamp)  # the virtual bus stamps a frame with time.time()
        if self.state == "OPERATION ENABLED":
            self.position = self.target  # the last SYNC's target, reached over the period since
        values = {0x6041: self.statusword(), 0x6064: self.position, 0x6077: self.torque}
        frame = b"".join(values[i].to_bytes(n, "little", signed=i != 0x6041) for i, _, n in self.mapping(0x1A00))
        self.node.network.send_message(0x180 + self.node.id, frame)
        if self.rpdo is not None:
            at = 0
            for index, _, n in self.mapping(0x1600):
                value = int.from_bytes(self.rpdo[at:at + n], "little", signed=index != 0x6040)
                at += n
                if index == 0x6040:
                    self.control(value)
                elif index == 0x607A and self.state == "OPERATION ENABLED":
                    self.target = value
                elif index == 0x60B2:
                    self.torque = value if self.state == "OPERATION ENABLED" else 0
        if self.state == "OPERATION ENABLED":
            self.applied.append((self.syncs, self.target))


@pytest.mark.wall_clock
def test_the_controller_streams_to_a_cia402_drive_it_did_not_write():
    """Six responders for the six motors, in real time (their heartbeats are canopen's, on
    the wall clock)."""
    channel = f"usrt-test-{os.getpid()}-responder"
    device = can.Bus(interface="virtual", channel=channel)
    network = canopen.Network(device)
    responders = [Responder(network, n) for n in range(1, 7)]
    notifier = can.Notifier(device, network.listeners, 0.005)
    module = ActuationModule().validate()
    # the responders' thread is not real-time: a TPDO may be as late as the bring-up lets a drive
    # take to answer an SDO (an exchange and its retries), not later
    module.can.tpdo_timeout_cycles = math.ceil(module.can.sdo_timeout_s * (module.can.sdo_retries + 1) * module.can.rate_hz)
    sp = smooth_move(module, seconds=0.3)
    run = StreamRun(module, sp, {"interface": "virtual", "channel": channel}, keep_log=True, rt_priority=RT_PRIORITY)
    try:
        report = run.run(realtime=True)
    finally:
        run.close()
        notifier.stop()
        # the last frames the controller sent (Disable Voltage, the NMT stop) may still wait on the
        # responders' bus: every one is answered, on a busy machine too
        while (frame := device.recv(0)) is not None:
            for listener in network.listeners:
                listener.on_message_received(frame)
        for r in responders:
            r.node.nmt.stop_heartbeat()
        device.shutdown()
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE, report.fault
    assert c.sync_loss_monitored == {n: False for n in range(1, 7)}  # no 0x2100: the controller did without
    assert c.host_loss_monitored == {n: False for n in range(1, 7)}  # no 0x1016, 0x6007: nor with these
    assert {tuple(r.mapping(0x1600)) for r in responders} == {((0x6040, 0, 2), (0x607A, 0, 4), (0x60B2, 0, 2))}
    rows = [cycle for cycle in c.log.cycles if cycle[2] == "stream"]
    assert len(rows) == len(sp.t)
    # the ideal drive is exactly where its last target put it: the following error the controller
    # logs at cycle k is the target of cycle k - 2 against the position read at k, which is that
    # target's -- or, when the busy machine delayed the responders' SYNC or TPDO by a period or
    # more, an error taken from an earlier TPDO, against a target sent before or after it: a
    # difference of two targets within that many cycles (measured: the responders' longest delay
    # answering a SYNC), never a position no target put the drive at
    late = max(max(r.sync_delays) for r in responders)
    back = int(max(1, np.ceil(late / c.period)))
    commanded = {row[0]: np.array(row[3], dtype=float) for row in c.log.cycles}
    for k, _, _, _, _, error, *_ in rows:
        window = [commanded[j] for j in range(k - 2 - back, k + 1) if j in commanded]
        explained = np.zeros(6, dtype=bool)
        for x in window:
            for y in window:
                explained |= np.array(error, dtype=float) == x - y
        assert explained.all(), (k, error, late)
    for i, r in enumerate(responders):  # what each drive applied is what was streamed to it
        assert set(int(p) for p in sp.position[:, i]) <= {target for _, target in r.applied}
        assert r.state == "SWITCH ON DISABLED" and r.node.nmt.state == "PRE-OPERATIONAL"
