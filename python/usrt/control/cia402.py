"""The CiA 402 profile as both ends of the bus use it: the drive's electronic data sheet,
the objects the cycle maps, the statusword decoded into canopen's state names, the
controlword commands and the device-control transitions, and the one-cycle-at-a-time path
to OPERATION ENABLED that the controller's sequencer follows (never canopen's blocking
``BaseNode402.state`` setter, which waits for the drive inside the call). The simulated
drives (``firmware_sim``) implement the drive's side from the same tables."""

import copy
import importlib.resources

import canopen
from canopen.profiles.p402 import State402

from usrt.control.actuation_module import MAX_AXES

#: the electronic data sheet of the project's drive: its object dictionary
EDS = str(importlib.resources.files(__package__) / "usrt_drive.eds")

#: 0x1000 device type, low word: the drive profile
DEVICE_PROFILE = 0x0192
#: CiA 301 multiple device modules: logical device k (from 1) has the profile's objects at
#: 0x6000 + AXIS_OFFSET * (k - 1) and its device type at 0x67FF + AXIS_OFFSET * (k - 1);
#: 0x1000's high word is 0xFFFF
AXIS_OFFSET = 0x800
MULTIPLE_DEVICES = 0xFFFF << 16

#: (index, subindex) of the objects the cycle carries
CONTROLWORD, STATUSWORD = (0x6040, 0), (0x6041, 0)
TARGET_POSITION, POSITION_ACTUAL = (0x607A, 0), (0x6064, 0)
TORQUE_OFFSET, TORQUE_ACTUAL = (0x60B2, 0), (0x6077, 0)
#: 0x60B1, counts/s: added to the velocity loop's input (the position loop's output) in CSP
VELOCITY_OFFSET = (0x60B1, 0)

#: the state names, in a fixed order: the index is the state code in logs
STATES = tuple(State402.SW_MASK)
STATE_CODE = {name: code for code, name in enumerate(STATES)}
UNKNOWN = -1  # no statusword received yet

CW_DISABLE_VOLTAGE = State402.CW_DISABLE_VOLTAGE   # 0x00
CW_QUICK_STOP = State402.CW_QUICK_STOP             # 0x02
CW_SHUTDOWN = State402.CW_SHUTDOWN                 # 0x06
CW_SWITCH_ON = State402.CW_SWITCH_ON               # 0x07 (also "disable operation")
CW_ENABLE_OPERATION = State402.CW_OPERATION_ENABLED  # 0x0F
CW_FAULT_RESET = 0x80                              # acts on the rising edge of bit 7

#: statusword bits beside the state
SW_VOLTAGE_ENABLED = 1 << 4
SW_REMOTE = 1 << 9
SW_FOLLOWING_ERROR = 1 << 13
#: bit 10, target reached: reserved in CSP's own table; by the general definition it is set
#: once a quick stop (or halt) has brought the drive to rest
SW_TARGET_REACHED = 1 << 10
#: bit 12 in CSP: 1 = the target position is the position loop's input (the drive follows
#: the command value), 0 = target position ignored
SW_FOLLOWS_TARGET = 1 << 12
#: bit 8 is manufacturer-specific; the project's drive: synchronised to the SYNC (the period
#: it measures is its 0x60C2)
SW_SYNCHRONISED = 1 << 8
SW_WARNING = 1 << 7

#: 0x2100 of the project's drive (manufacturer-specific): SYNC loss timeout, ms (0: off)
SYNC_LOSS_TIMEOUT = 0x2100
#: 0x2101 of the project's drive (manufacturer-specific, every axis of the node): the velocity
#: feed-forward it derives from its own interpolated reference, per mille; 0 when the master
#: streams the velocity offset 0x60B1 instead (both would feed the velocity forward twice)
VELOCITY_FEED_FORWARD = 0x2101
#: the RPDOs with a predefined COB-ID (CiA 301): RPDO n at 0x100 (n + 1) + node id
PREDEFINED_RPDOS = 4

#: EMCY error codes the drives send (CiA 301, CiA 402), as the controller names them
EMCY_CODES = {
    0x2310: "continuous over-current",
    0x6320: "parameter error: the interpolation period 0x60C2 is not the SYNC period the drive measures",
    0x8130: "heartbeat or life guard error",
    0x8611: "following error",
    0x8700: "sync controller: SYNC lost for longer than the drive's SYNC loss timeout",
}

#: CiA 402 operation mode: cyclic synchronous position
MODE_CSP = 8

#: 0x605A quick stop option code 6: decelerate on the quick-stop ramp, stay in QUICK STOP ACTIVE
QUICK_STOP_HOLD = 6
#: 0x605A quick stop option code 2: decelerate on the quick-stop ramp, then SWITCH ON DISABLED
QUICK_STOP_DISABLE = 2

#: states in which the power stage is on and the position loop runs
POWERED = ("OPERATION ENABLED", "QUICK STOP ACTIVE")
#: the states a run ends in: power stage off, brake applied, voltage not enabled (READY
#: TO SWITCH ON and SWITCHED ON have the power stage off too, but report voltage enabled:
#: a controlword or two from torque)
DE_ENERGISED = ("NOT READY TO SWITCH ON", "SWITCH ON DISABLED", "FAULT")
#: states whose statusword has SW_VOLTAGE_ENABLED
VOLTAGE_ENABLED = ("READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED", "QUICK STOP ACTIVE")

#: (state, device-control command) -> next state, the commanded transitions (numbers as
#: in CiA 402); 1, 13, 14 happen in the drive on their own, 15 is the fault reset's edge
TRANSITIONS = {
    ("SWITCH ON DISABLED", "shutdown"): "READY TO SWITCH ON",           # 2
    ("READY TO SWITCH ON", "switch on"): "SWITCHED ON",                 # 3
    ("SWITCHED ON", "enable operation"): "OPERATION ENABLED",           # 4
    ("OPERATION ENABLED", "switch on"): "SWITCHED ON",                  # 5
    ("SWITCHED ON", "shutdown"): "READY TO SWITCH ON",                  # 6
    ("READY TO SWITCH ON", "disable voltage"): "SWITCH ON DISABLED",    # 7
    ("READY TO SWITCH ON", "quick stop"): "SWITCH ON DISABLED",         # 7
    ("OPERATION ENABLED", "shutdown"): "READY TO SWITCH ON",            # 8
    ("OPERATION ENABLED", "disable voltage"): "SWITCH ON DISABLED",     # 9
    ("SWITCHED ON", "disable voltage"): "SWITCH ON DISABLED",           # 10
    ("SWITCHED ON", "quick stop"): "SWITCH ON DISABLED",                # 10
    ("OPERATION ENABLED", "quick stop"): "QUICK STOP ACTIVE",           # 11
    ("QUICK STOP ACTIVE", "disable voltage"): "SWITCH ON DISABLED",     # 12
    ("QUICK STOP ACTIVE", "enable operation"): "OPERATION ENABLED",     # 16
}

#: the controlword that takes a drive one transition closer to OPERATION ENABLED
_TOWARDS_ENABLED = {
    "NOT READY TO SWITCH ON": CW_DISABLE_VOLTAGE,  # the drive leaves it on its own
    "SWITCH ON DISABLED": CW_SHUTDOWN,
    "READY TO SWITCH ON": CW_SWITCH_ON,
    "SWITCHED ON": CW_ENABLE_OPERATION,
    "OPERATION ENABLED": CW_ENABLE_OPERATION,
    "QUICK STOP ACTIVE": CW_DISABLE_VOLTAGE,       # back through SWITCH ON DISABLED
    "FAULT REACTION ACTIVE": CW_DISABLE_VOLTAGE,   # the drive ends it on its own
}


def command_of(controlword):
    """The device-control command a controlword encodes (CiA 402 table 5), or None."""
    if controlword & 0x82 == 0x00:
        return "disable voltage"
    if controlword & 0x86 == 0x02:
        return "quick stop"
    if controlword & 0x87 == 0x06:
        return "shutdown"
    if controlword & 0x8F == 0x07:
        return "switch on"
    if controlword & 0x8F == 0x0F:
        return "enable operation"
    return None


def code_of(statusword):
    """The state code of a statusword (an index of STATES), UNKNOWN if it matches none."""
    for code, (mask, value) in enumerate(State402.SW_MASK.values()):
        if statusword & mask == value:
            return code
    return UNKNOWN


def state_of(statusword):
    """The CiA 402 state name a statusword reports."""
    code = code_of(statusword)
    if code == UNKNOWN:
        raise ValueError(f"statusword 0x{statusword:04X} matches no CiA 402 state")
    return STATES[code]


def name_of(code):
    """The state name of a state code; "UNKNOWN" for UNKNOWN."""
    return STATES[code] if code >= 0 else "UNKNOWN"


def controlword_towards_enabled(state, previous_controlword):
    """One step of the enable sequence. A FAULT is reset by a rising edge of bit 7, so
    the controlword alternates 0x00 and 0x80 until the drive leaves FAULT."""
    if state == "FAULT":
        return CW_DISABLE_VOLTAGE if previous_controlword & CW_FAULT_RESET else CW_FAULT_RESET
    return _TOWARDS_ENABLED[state]


def interpolation_period(period):
    """0x60C2 (value, index): period = value * 10^index s, value <= 255, exact if possible."""
    for index in (-3, -4, -5, -6):
        value = period * 10.0 ** -index
        if value <= 255 and abs(value - round(value)) < 1e-6:
            return round(value), index
    for index in (-3, -4, -5, -6)[::-1]:
        value = period * 10.0 ** -index
        if value <= 255:
            return round(value), index
    return 255, -3


def velocity_rpdo(axes, axis):
    """The number of the RPDO that carries ``axis``'s velocity offset on a node with
    ``axes`` axes: ``axes + axis`` (RPDO2 on a single-axis drive, after every axis's
    RPDO of controlword, target and torque offset), or None where it would have no
    predefined COB-ID (more than two axes)."""
    number = axes + axis
    return number if 2 * axes <= PREDEFINED_RPDOS else None


def axis_index(index, axis):
    """The index of a profile object (0x6000..0x67FF) for ``axis`` (from 1)."""
    return index + AXIS_OFFSET * (axis - 1)


def object_dictionary(node_id, axes=1, eds=EDS):
    """The drive's object dictionary for a node with ``axes`` axes: the EDS as it is for
    one; for more, the CiA 301 layout of a multiple device module -- every profile object
    repeated for axis k at +0x800 (k - 1), each axis's device type at 0x67FF + 0x800 (k - 1),
    0x1000 marked 0xFFFF in its high word, and RPDO k / TPDO k (predefined COB-IDs,
    synchronous) mapping axis k's controlword, target and torque offset / statusword,
    position and torque actual; the RPDO :func:`velocity_rpdo` numbers maps axis k's
    velocity offset (none on a node of more than two axes).

    :raises ValueError: for more axes than :data:`MAX_AXES`."""
    od = canopen.import_od(eds, node_id)
    if axes == 1:
        return od
    if not 1 <= axes <= MAX_AXES:
        raise ValueError(f"a drive has 1..{MAX_AXES} axes here (one RPDO and TPDO with a predefined COB-ID each), "
                         f"not {axes}")
    profile = [obj for index, obj in od.items() if 0x6000 <= index < 0x6000 + AXIS_OFFSET]
    device_type = od[0x1000].default
    od[0x1000].default = MULTIPLE_DEVICES | device_type & 0xFFFF
    velocity = od[0x1401], od[0x1601]  # the single axis's RPDO2: axis 2's main RPDO takes its place
    for axis in range(1, axes + 1):
        number = velocity_rpdo(axes, axis)
        if number is not None:
            communication = _moved(velocity[0], 0x1400 + number - 1, f"{velocity[0].name} (axis {axis})")
            communication[1].default = 0x100 * number + 0x100 + node_id
            od.add_object(communication)
            mapping = _moved(velocity[1], 0x1600 + number - 1, f"{velocity[1].name} (axis {axis})")
            index, subindex = VELOCITY_OFFSET
            mapping[1].default = axis_index(index, axis) << 16 | subindex << 8 | (mapping[1].default & 0xFF)
            od.add_object(mapping)
        if axis > 1:
            for obj in profile:
                od.add_object(_moved(obj, axis_index(obj.index, axis), f"{obj.name} (axis {axis})"))
            for base, cob, objects in ((0x1400, 0x100 * axis + 0x100, (CONTROLWORD, TARGET_POSITION, TORQUE_OFFSET)),
                                       (0x1800, 0x100 * axis + 0x080, (STATUSWORD, POSITION_ACTUAL, TORQUE_ACTUAL))):
                communication = _moved(od[base], base + axis - 1, f"{od[base].name} (axis {axis})")
                communication[1].default = cob + node_id
                od.add_object(communication)
                mapping = _moved(od[base + 0x200], base + 0x200 + axis - 1, f"{od[base + 0x200].name} (axis {axis})")
                for sub, (index, subindex) in enumerate(objects, 1):
                    mapping[sub].default = axis_index(index, axis) << 16 | subindex << 8 | (mapping[sub].default & 0xFF)
                od.add_object(mapping)
        identity = canopen.objectdictionary.ODVariable(f"Device type (axis {axis})", axis_index(0x67FF, axis))
        identity.data_type, identity.access_type, identity.default = canopen.objectdictionary.UNSIGNED32, "ro", \
            device_type
        od.add_object(identity)
    return od


def _moved(obj, index, name):
    """A copy of an object dictionary entry at another index."""
    moved = copy.deepcopy(obj)
    moved.index, moved.name = index, name
    if not isinstance(moved, canopen.objectdictionary.ODVariable):
        for member in moved.values():
            member.index = index
    return moved
