"""An asyncio concurrency limit that serves waiters lowest priority value first.

The gateway takes one slot per LLM call. Candidates ask with their index as priority, so
when calls queue (a provider's rate limit, a small local server) the earliest candidates
get ahead, finish first, and early stop can cancel the later ones: the earliest-tie rule
makes the early candidates the ones that matter.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager


class PriorityLimiter:
    """At most ``limit`` holders at once; waiters are woken in (priority, arrival) order."""

    def __init__(self, limit: int) -> None:
        if limit < 1:
            raise ValueError("the concurrency limit must be at least 1")
        self.limit = limit
        self._free = limit
        self._waiters: list[tuple[float, int, asyncio.Future[None]]] = []
        self._seq = itertools.count()
        self.in_use = 0
        self.peak = 0

    async def acquire(self, priority: float = 0.0) -> None:
        if self._free > 0 and not self._waiters:
            self._free -= 1
            self._took()
            return
        fut: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._waiters, (priority, next(self._seq), fut))
        try:
            await fut
        except asyncio.CancelledError:
            if fut.done() and not fut.cancelled():
                self._took()  # woken and cancelled in the same breath: pass the slot on
                self.release()
            raise
        self._took()

    def release(self) -> None:
        self.in_use -= 1
        while self._waiters:
            _, _, fut = heapq.heappop(self._waiters)
            if not fut.done():
                fut.set_result(None)  # the slot goes straight to this waiter
                return
        self._free += 1

    def _took(self) -> None:
        self.in_use += 1
        self.peak = max(self.peak, self.in_use)

    @asynccontextmanager
    async def slot(self, priority: float = 0.0) -> AsyncIterator[None]:
        await self.acquire(priority)
        try:
            yield
        finally:
            self.release()
