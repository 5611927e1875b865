"""Control layer: from solved cable trajectories to motor setpoints, and over CAN
(CANopen CiA 402, cyclic synchronous position) to the actuation module's drives."""

from usrt.control.actuation_module import ActuationModule, CanSettings, Motor, Setpoints, SetpointLimitError
from usrt.control.control_settings import ControlSettings
from usrt.control.body_moment import BodyMomentTracking, body_moment_setpoints, read_body_moment
from usrt.control.bus_load import BusLoad, bus_load, check_bus_load, frame_bits
from usrt.control.cable_readings import CableElasticity, CableReadings
from usrt.control.controller import Controller, Phase
from usrt.control.interrupts import StopOnSignals
from usrt.control.kalman import KalmanNoise
from usrt.control.moment_plan import Binding, MomentPlan, plan_moment
from usrt.control.runners import RunReport, run_lockstep, run_realtime
from usrt.control.shape_estimation import ShapeEstimate, ShapeEstimator, read_drive_reports
from usrt.control.shape_feedback import ShapeFeedback

__all__ = ["ActuationModule", "CanSettings", "ControlSettings", "Motor", "Setpoints", "SetpointLimitError", "BusLoad", "bus_load",
           "check_bus_load", "frame_bits", "CableElasticity", "CableReadings", "Controller", "Phase", "StopOnSignals",
           "KalmanNoise", "RunReport", "run_lockstep", "run_realtime", "ShapeEstimate", "ShapeEstimator",
           "read_drive_reports", "ShapeFeedback", "BodyMomentTracking", "body_moment_setpoints", "read_body_moment",
           "Binding", "MomentPlan", "plan_moment"]
