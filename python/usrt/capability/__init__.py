"""What the tail can do: the capability envelope (:func:`envelope`: the largest sinusoidal
cable-space motion the motors can follow at each frequency and direction, by dynamic
simulation), and the small-signal model about a static equilibrium (:func:`linearize`: modes, damping
ratios, the frequency response from cable displacement to body wrench)."""

from usrt.capability.envelope_search import Envelope, envelope
from usrt.capability.small_signal import Linearization, Modes, bend_direction, linearize

__all__ = ["Envelope", "Linearization", "Modes", "bend_direction", "envelope", "linearize"]
