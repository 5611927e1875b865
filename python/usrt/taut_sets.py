"""Which cables of each segment are taut, in the one form a Solution holds: a boolean
array ``(samples, n_segments, 3)``, True where cable j + 1 of segment k + 1 is taut.

The engine names a sample's taut sets by a tuple per segment of the taut cables' numbers
(``((1, 2), (2, 3))``; ``()`` for none; None for an unsolved sample), the files by their
text (``pair_1 = "12"``, "0" for none, empty for an unsolved sample). The conversions from
and to those forms are here and nowhere else.
"""

import numpy as np

CABLES = 3


def from_engine(sets, n_segments):
    """The mask of the engine's per-sample taut sets (a sequence of per-segment tuples of
    cable numbers, or None for a sample without a solution: no taut cable)."""
    mask = np.zeros((len(sets), n_segments, CABLES), dtype=bool)
    for s, sample in enumerate(sets):
        if sample is None:
            continue
        for k, cables in enumerate(sample):
            for c in cables:
                mask[s, k, c - 1] = True
    return mask


def to_engine(mask, solved=None):
    """The engine's per-sample taut sets of a mask: a list of per-segment tuples of cable
    numbers, None where the sample is not ``solved``."""
    mask = np.asarray(mask, dtype=bool)
    ok = np.ones(len(mask), dtype=bool) if solved is None else np.asarray(solved, dtype=bool)
    # one tuple per distinct sample, shared by every sample with it: a long trajectory has a
    # handful, and a tuple of its own per sample would outweigh the arrays
    flat = mask.reshape(len(mask), int(np.prod(mask.shape[1:])))
    codes = np.zeros(len(mask), dtype=np.int64)
    for bit in range(flat.shape[1]):
        codes[flat[:, bit]] += 1 << bit
    codes[~ok] = -1
    distinct = {int(c): None if c < 0 else tuple(tuple(j + 1 for j in range(CABLES) if c >> (CABLES * k + j) & 1)
                                                 for k in range(mask.shape[1]))
                for c in np.unique(codes)}
    return [distinct[c] for c in codes.tolist()]


def set_text(cables):
    """The file text of one segment's taut set ((1, 2) -> "12", () -> "0")."""
    return "".join(str(c) for c in cables) or "0"


def to_text(mask, solved):
    """The CSV text per sample and segment: the taut cables' numbers ("12", "3", "0" for
    none), "" where the sample is not ``solved``. An object array ``(samples, n_segments)``."""
    mask = np.asarray(mask, dtype=bool)
    names = np.array(["".join(str(j + 1) for j in range(CABLES) if bits >> j & 1) or "0"
                      for bits in range(1 << CABLES)], dtype=object)
    bits = (mask * (1 << np.arange(CABLES))).sum(axis=-1)
    text = names[bits]
    text[~np.asarray(solved, dtype=bool)] = ""
    return text


def from_text(cells):
    """The mask of CSV taut-set texts ``(samples, n_segments)`` (inverse of :func:`to_text`)."""
    cells = np.asarray(cells, dtype=object)
    mask = np.zeros(cells.shape + (CABLES,), dtype=bool)
    for j in range(CABLES):
        digit = str(j + 1)
        mask[..., j] = np.vectorize(lambda s: digit in s, otypes=[bool])(cells) if cells.size else False
    return mask


def switches(t, mask, solved):
    """Each change of a segment's taut set between consecutive solved samples:
    ``{"t", "segment", "from", "to"}`` with the sets as file text, in time order."""
    text = to_text(mask, solved)
    out = []
    ok = np.asarray(solved, dtype=bool)
    for k in range(text.shape[1]):
        change = np.nonzero(ok[1:] & ok[:-1] & (text[1:, k] != text[:-1, k]))[0] + 1
        out += [{"t": float(t[s]), "segment": k + 1, "from": text[s - 1, k], "to": text[s, k]} for s in change]
    out.sort(key=lambda w: w["t"])
    return out
