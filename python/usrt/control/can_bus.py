"""Opening the bus the way python-can's own tools do: options given on the command line
win, then the module file's ``[can]`` table, then python-can's configuration (its
environment variables and ``~/.canrc``), and last the in-process ``virtual`` bus.

On a Linux host a virtual SocketCAN bus stands in for a real one::

    ip link add dev vcan0 type vcan && ip link set up vcan0
    usrt-run --trajectory examples/sweep.csv --can --sim -i socketcan -c vcan0
"""

import can
import can.cli

from usrt.errors import InputError

DEFAULT_VIRTUAL_CHANNEL = "usrt"
_KEYS = ("interface", "channel", "bitrate", "fd", "data_bitrate", "timing")


def add_bus_arguments(parser):
    can.cli.add_bus_arguments(parser, group_title="CAN bus (python-can options; unset ones come from the module "
                                                  "file, python-can's config, then the virtual bus)")


def bus_config(settings, namespace=None):
    """The python-can configuration for ``can.Bus(**config)``."""
    config = {key: getattr(settings, key) for key in ("interface", "channel") if getattr(settings, key)}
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
