"""The drive's side of the CiA 402 state machine: controlword commands in, state and
statusword out (state names as canopen's ``State402``), by the profile's tables in
:mod:`usrt.control.cia402`; what a real drive adds -- states it refuses (fault
injection), a transition it holds back until a condition holds (``gate``: CSP enables
only synchronised to the SYNC), a controlword repeated every cycle acting once -- is
here. Beside the state, the statusword carries bits 7 (warning), 8 (synchronised: the
project's manufacturer-specific use), 10 (a quick stop at rest), 12 (CSP: the target
position is followed) and 13 (following error)."""

from canopen.profiles.p402 import State402

from usrt.control.cia402 import (CW_FAULT_RESET, SW_FOLLOWING_ERROR, SW_FOLLOWS_TARGET, SW_REMOTE, SW_SYNCHRONISED,
                                 SW_TARGET_REACHED, SW_VOLTAGE_ENABLED, SW_WARNING, TRANSITIONS, VOLTAGE_ENABLED,
                                 command_of)


class Cia402StateMachine:
    def __init__(self, refuse=(), gate=None):
        """``gate(state)``: False holds a transition into ``state`` back (the controlword
        is looked at again when it comes again)."""
        self.state = "NOT READY TO SWITCH ON"
        self.refuse = set(refuse)   # fault injection: states this drive will not enter
        self.gate = gate or (lambda state: True)
        self.following_error = False
        self.target_reached = False  # statusword bit 10: a quick stop has come to rest
        self.synchronised = False    # bit 8; with OPERATION ENABLED in CSP, bit 12
        self.csp = False
        self.warning = False         # bit 7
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
            target = TRANSITIONS.get((self.state, command_of(controlword)))
            if target is not None and target not in self.refuse:
                if not self.gate(target):
                    self._settled = None  # held back: the next controlword is looked at again
                    return self.state
                self.state = target
        if self.state != self._settled:
            self._settled = None  # a transition: the same controlword may act again (e.g. a reset edge)
        return self.state

    def fault(self):
        self.state = "FAULT"  # 13 and 14: the reaction (brake on, power off) is immediate

    def statusword(self):
        key = (self.state, self.following_error, self.target_reached, self.synchronised, self.csp, self.warning)
        try:
            return self._words[key]
        except KeyError:
            word = self._words[key] = self._statusword()
            return word

    def _statusword(self):
        word = State402.SW_MASK[self.state][1] | SW_REMOTE
        if self.state in VOLTAGE_ENABLED:
            word |= SW_VOLTAGE_ENABLED
        if self.following_error:
            word |= SW_FOLLOWING_ERROR
        if self.target_reached:
            word |= SW_TARGET_REACHED
        if self.synchronised:
            word |= SW_SYNCHRONISED
            if self.csp and self.state == "OPERATION ENABLED":
                word |= SW_FOLLOWS_TARGET
        if self.warning:
            word |= SW_WARNING
        return word
