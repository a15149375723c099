"""The shared parameter blob: the tables (spring nodes, gain lookup tables) of a batch."""

from __future__ import annotations

import numpy as np

__all__ = ["Blob"]


class Blob:
    """Append-only store of float tables, one flat array for the compiled code.

    The same table object (by identity) is stored once.

    Examples
    --------
    >>> blob = Blob()
    >>> t = np.arange(3.0)
    >>> blob.add(t), blob.add(t), blob.add(np.ones(2))
    (0, 0, 3)
    >>> blob.array().tolist()
    [0.0, 1.0, 2.0, 1.0, 1.0]
    """

    def __init__(self) -> None:
        self._parts: list[np.ndarray] = []
        self._offsets: dict[int, tuple[int, np.ndarray]] = {}
        self._size = 0

    def add(self, table: np.ndarray) -> int:
        """Offset of ``table`` in the blob (added on first sight)."""
        key = id(table)
        if key in self._offsets and self._offsets[key][1] is table:
            return self._offsets[key][0]
        offset = self._size
        part = np.ascontiguousarray(table, dtype=float).ravel()
        self._parts.append(part)
        self._offsets[key] = (offset, table)
        self._size += part.size
        return offset

    def array(self) -> np.ndarray:
        """The flat blob (at least one element, so that compiled code never sees an empty one)."""
        if not self._parts:
            return np.zeros(1)
        return np.concatenate(self._parts)
