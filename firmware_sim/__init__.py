"""Simulated drives of the six-motor actuation module (CANopen CiA 402 on a python-can
bus) for hardware-in-the-loop tests of the control layer. Empty in this release."""
