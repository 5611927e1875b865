"""A canopen Network whose periodic transmissions run on the module's own clock.

canopen's heartbeat producer (``NmtSlave.start_heartbeat``) asks the network for a
periodic task, which python-can runs in a thread on the wall clock. The simulated
module advances its clock itself -- by one cycle at a time in lockstep, by the wall
clock when it runs standalone -- so its heartbeats are due in module time instead, and
a lockstep run is the same every time. Every transmission passes ``send_filter``, where
fault injection drops frames or silences a drive.
"""

import canopen


class ClockTask:
    """What ``send_periodic`` returns: stop() and update(data), like canopen's task."""

    def __init__(self, network, can_id, data, period):
        self.network, self.can_id, self.data, self.period = network, can_id, bytes(data), period
        self.due = network.now  # the first transmission is immediate, as python-can's

    def fire(self, now):
        while self.due <= now + 1e-12:
            self.network.send_message(self.can_id, self.data)
            self.due += self.period

    def stop(self):
        if self in self.network.tasks:
            self.network.tasks.remove(self)

    def update(self, data):
        self.data = bytes(data)


class ClockNetwork(canopen.Network):
    def __init__(self, bus, send_filter=None):
        super().__init__(bus)
        self.now = 0.0
        self.tasks = []
        self._next_due = float("inf")  # the earliest task's: the cycles between fire none
        self.send_filter = send_filter or (lambda can_id: True)

    def send_periodic(self, can_id, data, period, remote=False):
        task = ClockTask(self, can_id, data, period)
        self.tasks.append(task)
        task.fire(self.now)
        self._next_due = min(self._next_due, task.due)
        return task

    def send_message(self, can_id, data, remote=False):
        if self.send_filter(can_id):
            super().send_message(can_id, data, remote)

    def advance_to(self, now):
        self.now = now
        if now + 1e-12 < self._next_due:
            return
        for task in list(self.tasks):
            task.fire(now)
        self._next_due = min((task.due for task in self.tasks), default=float("inf"))
