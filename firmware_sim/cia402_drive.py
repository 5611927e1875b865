"""The drive's side of the CiA 402 state machine: controlword commands in, state and
statusword out (state names as canopen's ``State402``)."""

from canopen.profiles.p402 import State402

from usrt.control.cia402 import CW_FAULT_RESET

#: states in which the power stage is on and the position loop runs
POWERED = ("OPERATION ENABLED", "QUICK STOP ACTIVE")
_VOLTAGE_ENABLED = ("READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED", "QUICK STOP ACTIVE")
_REMOTE = 1 << 9
_VOLTAGE = 1 << 4
_FOLLOWING_ERROR = 1 << 13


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


# (state, command) -> next state
_TRANSITIONS = {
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


class Cia402StateMachine:
    def __init__(self, refuse=()):
        self.state = "NOT READY TO SWITCH ON"
        self.refuse = set(refuse)   # fault injection: states this drive will not enter
        self.following_error = False
        self._previous = 0
        self._settled = None        # the state the last controlword left: repeating it changes nothing
        self._words = {}

    def boot(self):
        self.state = "SWITCH ON DISABLED"  # transition 1, once the drive has initialised

    def command(self, controlword):
        """Apply a controlword; returns the state after it."""
        if controlword == self._previous and self.state == self._settled:
            return self.state
        rising_reset = controlword & CW_FAULT_RESET and not self._previous & CW_FAULT_RESET
        self._previous = controlword
        self._settled = self.state
        if self.state == "FAULT":
            if rising_reset and "SWITCH ON DISABLED" not in self.refuse:
                self.state = "SWITCH ON DISABLED"                     # 15
        elif self.state not in ("NOT READY TO SWITCH ON", "FAULT REACTION ACTIVE"):
            target = _TRANSITIONS.get((self.state, command_of(controlword)))
            if target is not None and target not in self.refuse:
                self.state = target
        if self.state != self._settled:
            self._settled = None  # a transition: the same controlword may act again (e.g. a reset edge)
        return self.state

    def fault(self):
        self.state = "FAULT"  # 13 and 14: the reaction (brake on, power off) is immediate

    def statusword(self):
        key = (self.state, self.following_error)
        word = self._words.get(key)
        if word is None:
            word = self._words[key] = self._statusword()
        return word

    def _statusword(self):
        word = State402.SW_MASK[self.state][1] | _REMOTE
        if self.state in _VOLTAGE_ENABLED:
            word |= _VOLTAGE
        if self.following_error:
            word |= _FOLLOWING_ERROR
        return word
