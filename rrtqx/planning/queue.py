"""Indexed binary min-heap with decrease-key, update and removal: the reference model of the queue Q
of RRT^X (the planner runs the compiled heap of :mod:`rrtqx.planning._rrtx_kernel`, which the tests
check against this one).

RRT^X needs, besides push and pop, a membership test, an update of a member's key in either
direction (``verrifyQueue``, Algorithm 13) and the removal of an arbitrary member
(``verrifyOrphan``, Algorithm 10).  Python's :mod:`heapq` has none of these, so the heap
keeps, for every member, its slot (``pos``) and restores heap order from that slot.
"""

from __future__ import annotations

__all__ = ["IndexedHeap"]


class IndexedHeap:
    """A binary min-heap of integer items with tuple keys, addressable by item.

    Keys are compared lexicographically (RRT^X uses ``(min(g, lmc), g)``).

    Examples
    --------
    >>> h = IndexedHeap()
    >>> h.push(3, (1.0, 2.0)); h.push(5, (0.5, 0.5))
    >>> h.pop()
    5
    """

    __slots__ = ("_items", "_keys", "_pos")

    def __init__(self):
        self._items: list[int] = []
        self._keys: list[tuple] = []
        self._pos: dict[int, int] = {}

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, item) -> bool:
        return item in self._pos

    def __bool__(self) -> bool:
        return bool(self._items)

    def items(self) -> list[int]:
        """The members, in heap (slot) order."""
        return list(self._items)

    def key(self, item) -> tuple:
        """The stored key of a member."""
        return self._keys[self._pos[item]]

    def top(self) -> int:
        """The member with the smallest key (IndexError if empty)."""
        return self._items[0]

    def top_key(self) -> tuple:
        """The smallest key (IndexError if empty)."""
        return self._keys[0]

    def push(self, item: int, key: tuple) -> None:
        """Insert ``item`` with ``key``, or update its key if it is a member (verrifyQueue)."""
        i = self._pos.get(item)
        if i is not None:
            old = self._keys[i]
            self._keys[i] = key
            if key < old:
                self._up(i)
            elif old < key:
                self._down(i)
            return
        i = len(self._items)
        self._items.append(item)
        self._keys.append(key)
        self._pos[item] = i
        self._up(i)

    update = push

    def pop(self) -> int:
        """Remove and return the member with the smallest key."""
        items, keys = self._items, self._keys
        top = items[0]
        last_item = items.pop()
        last_key = keys.pop()
        del self._pos[top]
        if items:
            items[0] = last_item
            keys[0] = last_key
            self._pos[last_item] = 0
            self._down(0)
        return top

    def remove(self, item: int) -> bool:
        """Remove ``item`` if it is a member; return whether it was."""
        i = self._pos.pop(item, None)
        if i is None:
            return False
        items, keys = self._items, self._keys
        last_item = items.pop()
        last_key = keys.pop()
        if i < len(items):
            old = keys[i]
            items[i] = last_item
            keys[i] = last_key
            self._pos[last_item] = i
            if last_key < old:
                self._up(i)
            else:
                self._down(i)
        return True

    def clear(self) -> None:
        """Remove every member."""
        self._items.clear()
        self._keys.clear()
        self._pos.clear()

    def _up(self, i: int) -> None:
        items, keys, pos = self._items, self._keys, self._pos
        item, key = items[i], keys[i]
        while i > 0:
            parent = (i - 1) >> 1
            pk = keys[parent]
            if key < pk:
                items[i] = items[parent]
                keys[i] = pk
                pos[items[i]] = i
                i = parent
            else:
                break
        items[i] = item
        keys[i] = key
        pos[item] = i

    def _down(self, i: int) -> None:
        items, keys, pos = self._items, self._keys, self._pos
        n = len(items)
        item, key = items[i], keys[i]
        while True:
            c = 2 * i + 1
            if c >= n:
                break
            if c + 1 < n and keys[c + 1] < keys[c]:
                c += 1
            if keys[c] < key:
                items[i] = items[c]
                keys[i] = keys[c]
                pos[items[i]] = i
                i = c
            else:
                break
        items[i] = item
        keys[i] = key
        pos[item] = i

    def check(self, key_of=None) -> list[str]:
        """Return violations of the heap invariants (empty list when consistent).

        Parameters
        ----------
        key_of : callable, optional
            ``key_of(item)`` giving the *current* key; when given, each stored key must
            equal it.

        Returns
        -------
        list of str
            One message per violation: slot index mismatch, duplicate member, heap order,
            stale key.
        """
        errs = []
        if len(self._pos) != len(self._items):
            errs.append(f"heap: {len(self._items)} slots but {len(self._pos)} indexed items")
        seen = set()
        for i, it in enumerate(self._items):
            if it in seen:
                errs.append(f"heap: item {it} appears twice")
            seen.add(it)
            if self._pos.get(it) != i:
                errs.append(f"heap: item {it} in slot {i} but indexed at {self._pos.get(it)}")
            if i > 0 and self._keys[i] < self._keys[(i - 1) >> 1]:
                errs.append(f"heap: order violated at slot {i}")
            if key_of is not None and tuple(key_of(it)) != tuple(self._keys[i]):
                errs.append(f"heap: item {it} stored key {self._keys[i]} != current {key_of(it)}")
        return errs
