"""The master's own heartbeat, and what the drives do without it: CiA 301's NMT heartbeat
(COB-ID 0x700 + the master's node id, ``[can] host_node_id``; one byte, its NMT state,
OPERATIONAL) consumed by each drive, whose abort connection option code (CiA 402's
0x6007) says what it does when the heartbeat stops.

The controller sends it itself, once a cycle from :meth:`Controller.step` -- lockstep
and real time alike -- and before each SDO transfer of the end of the run: so it stops
when the loop stops, whether the process died or hangs (a callback that blocks, a
stalled thread). Never from a periodic task: canopen's own producer
(``NmtSlave.start_heartbeat``) and python-can's ``send_periodic`` run in a thread or in
the kernel's broadcast manager, which go on while the loop is stuck, as the SYNC does.

At bring-up each drive that has the objects gets its heartbeat consumer 0x1016 sub 1
(the master's node id in bits 16..23, the consumer time in ms in bits 0..15:
``[can] host_heartbeat_timeout_cycles`` of the cycle, rounded up) and its 0x6007
(``[can] host_loss_reaction``: 2, Disable Voltage; 3, Quick Stop), each read back. A
drive's consumer starts with the first heartbeat it receives and runs in NMT
PRE-OPERATIONAL as in OPERATIONAL (CiA 301); the end of the run turns it off (time 0)
on each drive confirmed de-energised.
"""

import can
from canopen.nmt import NMT_STATES

from usrt.control.actuation_module import HOST_LOSS_REACTIONS

#: the heartbeat consumer time of a drive (CiA 301): sub-index 1, the first producer it watches
HEARTBEAT_CONSUMER = (0x1016, 1)
#: the abort connection option code of an axis (CiA 402)
ABORT_CONNECTION = 0x6007
HEARTBEAT_BASE = 0x700
OPERATIONAL = next(code for code, name in NMT_STATES.items() if name == "OPERATIONAL")


def heartbeat_cob(node_id):
    return HEARTBEAT_BASE + node_id


def consumer_entry(settings):
    """0x1016 sub 1 for ``settings`` (CanSettings): watch the master, its timeout in ms."""
    return settings.host_node_id << 16 | settings.host_heartbeat_timeout_ms()


def abort_connection_code(settings):
    """0x6007 for ``settings``' host_loss_reaction."""
    return HOST_LOSS_REACTIONS[settings.host_loss_reaction]


class HostHeartbeat:
    """The heartbeat of node ``node_id`` on ``bus``, one frame a :meth:`beat`."""

    def __init__(self, bus, node_id):
        self.bus = bus
        self.message = can.Message(arbitration_id=heartbeat_cob(node_id), data=bytes([OPERATIONAL]),
                                   is_extended_id=False)
        self.message.data = bytes(self.message.data)  # immutable: the virtual bus copies a bytearray slowly
        self.sent = 0          # heartbeats gone out
        self.send_errors = 0   # heartbeats the bus refused (the drives see them as missing)

    def beat(self):
        """Send one heartbeat; a send error is counted, never raised (it is the drives' to see)."""
        try:
            self.bus.send(self.message)
        except can.CanError:
            self.send_errors += 1
            return
        self.sent += 1
