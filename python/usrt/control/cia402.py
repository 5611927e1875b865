"""CiA 402 drive states, as both ends of the bus see them: the statusword decoded into
canopen's state names, the controlword commands, and the one-cycle-at-a-time path to
OPERATION ENABLED that the controller's sequencer follows (never canopen's blocking
``BaseNode402.state`` setter, which waits for the drive inside the call)."""

from canopen.profiles.p402 import State402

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

#: CiA 402 operation mode: cyclic synchronous position
MODE_CSP = 8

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


def controlword_towards_enabled(state, previous_controlword):
    """One step of the enable sequence. A FAULT is reset by a rising edge of bit 7, so
    the controlword alternates 0x00 and 0x80 until the drive leaves FAULT."""
    if state == "FAULT":
        return CW_DISABLE_VOLTAGE if previous_controlword & CW_FAULT_RESET else CW_FAULT_RESET
    return _TOWARDS_ENABLED[state]
