"""Simulated drives of the six-motor actuation module: CANopen CiA 402 servo drives in
cyclic synchronous position mode, on any python-can bus, for hardware-in-the-loop tests
of :mod:`usrt.control` (and for a real master on a vcan bus: ``usrt-firmware-sim``)."""

from firmware_sim.drive import MotorModel, SimulatedDrive
from firmware_sim.faults import DriveFaults, FaultPlan, FaultyBus
from firmware_sim.loads import ConstantLoad, SpringLoad, TorqueProfile, tension_profile
from firmware_sim.module import SimulatedModule
from firmware_sim.tail_plant import TailPlant

__all__ = ["MotorModel", "SimulatedDrive", "SimulatedModule", "TailPlant", "DriveFaults", "FaultPlan", "FaultyBus",
           "ConstantLoad", "SpringLoad", "TorqueProfile", "tension_profile"]
