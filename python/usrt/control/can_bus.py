"""Opening the bus the way python-can's own tools do: options given on the command line
win, then the module file's ``[can]`` table, then python-can's configuration (its
environment variables and ``~/.canrc``), and last the in-process ``virtual`` bus.

The bitrate is resolved the same way, once (1 Mbit/s if nobody sets one; a bit timing
given instead carries its own): the configuration always holds it, and that one value
opens the bus, sizes the bus-load check and goes in the summary.

On a Linux host a virtual SocketCAN bus stands in for a real one::

    ip link add dev vcan0 type vcan && ip link set up vcan0
    usrt-run --trajectory examples/sweep.csv --can --sim -i socketcan -c vcan0
"""

import can
import can.cli

from usrt.control.bus_load import DEFAULT_BITRATE
from usrt.errors import InputError

DEFAULT_VIRTUAL_CHANNEL = "usrt"
_KEYS = ("interface", "channel", "bitrate", "fd", "data_bitrate", "timing")


def add_bus_arguments(parser):
    can.cli.add_bus_arguments(parser, group_title="CAN bus (python-can options; unset ones come from the module "
                                                  "file, python-can's config, then the virtual bus)")


def bus_config(settings, namespace=None):
    """The python-can configuration for ``can.Bus(**config)``, its ``bitrate`` (bit/s)
    always set."""
    config = {key: getattr(settings, key) for key in ("interface", "channel", "bitrate") if getattr(settings, key)}
    for key in _KEYS:
        if namespace is not None and key in namespace:
            config[key] = getattr(namespace, key)
    if namespace is not None and "bus_kwargs" in namespace:
        config.update(namespace.bus_kwargs)
    try:
        config = can.util.load_config(config=config)
    except can.CanInterfaceNotImplementedError:
        # no interface named anywhere: fall back to the in-process bus
        config = can.util.load_config(config=dict(config, interface="virtual"))
    if config["interface"] == "virtual" and not config.get("channel"):
        config["channel"] = DEFAULT_VIRTUAL_CHANNEL
    timing = config.get("timing")
    if timing is not None:  # can.BitTiming or, for CAN FD, can.BitTimingFd (its arbitration phase)
        config["bitrate"] = getattr(timing, "bitrate", None) or getattr(timing, "nom_bitrate")
    if config.get("bitrate") is None:
        config["bitrate"] = DEFAULT_BITRATE
    try:
        config["bitrate"] = int(config["bitrate"])
    except (TypeError, ValueError):
        raise InputError(f"bitrate {config['bitrate']!r}: expected a number of bit/s") from None
    if config["bitrate"] <= 0:
        raise InputError(f"bitrate {config['bitrate']}: must be > 0 bit/s")
    return {k: v for k, v in config.items() if v is not None}


def open_bus(config):
    """:raises InputError: naming the interface and channel when the bus cannot be opened."""
    try:
        return can.Bus(**config)
    except (can.CanError, OSError, ValueError, ImportError) as e:
        hint = " (is vcan0 up? ip link add dev vcan0 type vcan && ip link set up vcan0)" \
            if config.get("interface") == "socketcan" else ""
        raise InputError(f"cannot open the CAN bus {config.get('interface')}:{config.get('channel')}: {e}{hint}") \
            from None
