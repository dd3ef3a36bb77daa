"""Pickling and ``copy.deepcopy`` of the soccer envs, into independent envs that continue the
same trajectory bit for bit.

Two things stand in the way of the default copy. The world's pybullet state lives in a client
that cannot be copied; ``SoccerWorld`` rebuilds and replays itself in a client of its own
(world_replay.py). And the envs' hot paths keep numpy *views* into preallocated buffers (a
camera's per-robot rows, an observation builder's parts, a delay line's slots): the default
copy turns every view into an array of its own, so the copied env would write into buffers it
no longer reads. ``CopyableEnv`` (a base class of every soccer env) therefore pickles its
attributes with each array replaced by a reference to the memory it lies in -- a root array
(one that owns its memory) with the view's offset, shape, strides and dtype -- and rebuilds the
views into the copied roots, so that views share memory in the copy as they do in the original.
"""

from __future__ import annotations

import io
import pickle
from typing import Any

import numpy as np

__all__ = ["CopyableEnv"]


def _root(array: np.ndarray) -> np.ndarray:
    """The array at the end of ``array``'s chain of bases that still is an ndarray."""
    while isinstance(array.base, np.ndarray):
        array = array.base
    return array


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


class _ViewPickler(pickle.Pickler):
    """Pickles an object graph with every numeric array as a persistent reference
    (root index, offset, shape, strides, dtype, writeable)."""

    def __init__(self, file: io.BytesIO) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self.roots: list[np.ndarray] = []
        self._root_index: dict[int, int] = {}
        self._keep: list[np.ndarray] = []  # the arrays seen, alive while their ids are in use

    def persistent_id(self, obj: Any) -> Any:
        if type(obj) is not np.ndarray or obj.dtype.hasobject:
            return None
        root = _root(obj)
        key = id(root)
        index = self._root_index.get(key)
        if index is None:
            index = self._root_index[key] = len(self.roots)
            # A root whose memory belongs to something else (bytes, a buffer) is copied.
            self.roots.append(root if root.base is None else root.copy())
            self._keep.append(root)
        self._keep.append(obj)
        offset = _address(obj) - _address(root)
        return ("array", index, offset, obj.shape, obj.strides, obj.dtype.str,
                bool(obj.flags.writeable))


class _ViewUnpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, roots: list[np.ndarray]) -> None:
        super().__init__(file)
        self.roots = roots
        self._made: dict[tuple, np.ndarray] = {}

    def persistent_load(self, pid: Any) -> Any:
        _, index, offset, shape, strides, dtype, writeable = pid
        key = (index, offset, shape, strides, dtype)
        array = self._made.get(key)
        if array is None:
            root = self.roots[index]
            array = np.ndarray(shape, dtype=np.dtype(dtype), buffer=root, offset=offset,
                               strides=strides)
            if not writeable:
                array.flags.writeable = False
            self._made[key] = array
        return array


class CopyableEnv:
    """A base class that makes an env's copies (``pickle``, ``copy.deepcopy``) independent and
    exact: the views among its arrays are kept, and its world rebuilds itself in a client of
    its own (``SoccerWorld.__getstate__``)."""

    def __getstate__(self) -> dict[str, Any]:
        buffer = io.BytesIO()
        pickler = _ViewPickler(buffer)
        pickler.dump(self.__dict__)
        return {"attributes": buffer.getvalue(), "arrays": pickler.roots}

    def __setstate__(self, state: dict[str, Any]) -> None:
        roots = [np.array(root, copy=True) for root in state["arrays"]]
        attributes = _ViewUnpickler(io.BytesIO(state["attributes"]), roots).load()
        self.__dict__.update(attributes)
