"""The byte layout of a mapped PDO, compiled once from canopen's PDO map into a
``struct.Struct``: the cycle loop packs and unpacks whole frames with it instead of
setting canopen's PDO variables one at a time (a tenth of the cost)."""

import struct

from canopen import objectdictionary as od

_FORMAT = {od.INTEGER8: "b", od.UNSIGNED8: "B", od.INTEGER16: "h", od.UNSIGNED16: "H",
           od.INTEGER32: "i", od.UNSIGNED32: "I"}


def pdo_struct(pdo_map):
    """``(struct.Struct, [(index, subindex), ...])`` of a byte-aligned PDO map.

    :raises ValueError: for a variable that is not a whole-byte integer at a byte offset.
    """
    fmt, keys, offset = "<", [], 0
    for var in pdo_map.map:
        code = _FORMAT.get(var.od.data_type)
        if code is None or var.offset != offset or var.length != 8 * struct.calcsize(code):
            raise ValueError(f"{pdo_map.name}: 0x{var.index:04X}:{var.subindex:02X} ({var.name}) is not a "
                             f"byte-aligned integer; the cycle loop cannot pack it")
        fmt += code
        keys.append((var.index, var.subindex))
        offset += var.length
    return struct.Struct(fmt), keys
