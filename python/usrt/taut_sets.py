"""Which cables of each segment are taut, in the one form a Solution holds: a boolean
array ``(samples, n_segments, 3)``, True where cable j + 1 of segment k + 1 is taut.

The engine names a segment's taut set by a decimal code (12: cables 1 and 2; 3: cable 3
alone; 0: none), the files by its text (``pair_1 = "12"``, empty for an unsolved sample).
The conversions from and to those forms are here and nowhere else.
"""

import numpy as np

CABLES = 3


def from_engine(codes):
    """The mask of engine taut-set codes ``(samples, n_segments)``; a negative code (no
    solution) gives no taut cable."""
    codes = np.asarray(codes, dtype=np.int64)
    mask = np.zeros(codes.shape + (CABLES,), dtype=bool)
    for j in range(CABLES):
        digit = j + 1
        c = codes.copy()
        while True:  # any decimal digit of the code equal to the cable number
            hit = (c > 0) & (c % 10 == digit)
            mask[..., j] |= hit
            c //= 10
            if not (c > 0).any():
                break
    return mask


def to_engine(mask):
    """Engine codes ``(samples, n_segments)`` of a mask: the taut cables' numbers in
    ascending order as decimal digits (0 for none)."""
    mask = np.asarray(mask, dtype=bool)
    codes = np.zeros(mask.shape[:-1], dtype=np.int64)
    for j in range(CABLES):
        codes = np.where(mask[..., j], codes * 10 + (j + 1), codes)
    return codes


def code_text(code):
    """The file text of one engine code (12 -> "12")."""
    return str(int(code))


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
