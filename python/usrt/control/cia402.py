"""The CiA 402 profile as both ends of the bus use it: the drive's electronic data sheet,
the objects the cycle maps, the statusword decoded into canopen's state names, the
controlword commands and the device-control transitions, and the one-cycle-at-a-time path
to OPERATION ENABLED that the controller's sequencer follows (never canopen's blocking
``BaseNode402.state`` setter, which waits for the drive inside the call). The simulated
drives (``firmware_sim``) implement the drive's side from the same tables."""

import importlib.resources

from canopen.profiles.p402 import State402

#: the electronic data sheet of the project's drive: its object dictionary
EDS = str(importlib.resources.files(__package__) / "usrt_drive.eds")

#: 0x1000 device type, low word: the drive profile
DEVICE_PROFILE = 0x0192

#: (index, subindex) of the objects the cycle carries
CONTROLWORD, STATUSWORD = (0x6040, 0), (0x6041, 0)
TARGET_POSITION, POSITION_ACTUAL = (0x607A, 0), (0x6064, 0)
TORQUE_OFFSET, TORQUE_ACTUAL = (0x60B2, 0), (0x6077, 0)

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

#: CiA 402 operation mode: cyclic synchronous position
MODE_CSP = 8

#: 0x605A quick stop option code 6: decelerate on the quick-stop ramp, stay in QUICK STOP ACTIVE
QUICK_STOP_HOLD = 6

#: states in which the power stage is on and the position loop runs
POWERED = ("OPERATION ENABLED", "QUICK STOP ACTIVE")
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
