"""The priority concurrency limit: never more than the limit, lowest priority first."""

from __future__ import annotations

import asyncio

import pytest

from stretch_pref.llm.limiter import PriorityLimiter


def test_limit_and_priority_order() -> None:
    limiter = PriorityLimiter(2)
    order: list[int] = []

    async def job(p: int) -> None:
        async with limiter.slot(p):
            order.append(p)
            await asyncio.sleep(0.01)

    async def main() -> None:
        await asyncio.gather(*(job(p) for p in (9, 8, 5, 1, 7, 3)))

    asyncio.run(main())
    assert limiter.peak == 2 and limiter.in_use == 0
    assert order[:2] == [9, 8] and order[2:] == [1, 3, 5, 7]


def test_a_cancelled_waiter_gives_up_its_place() -> None:
    limiter = PriorityLimiter(1)

    async def main() -> list[str]:
        got: list[str] = []
        await limiter.acquire(0)
        waiter = asyncio.create_task(limiter.acquire(1))
        other = asyncio.create_task(limiter.acquire(2))
        await asyncio.sleep(0)
        waiter.cancel()
        limiter.release()
        await other
        got.append("other")
        limiter.release()
        assert limiter.in_use == 0
        await asyncio.wait_for(limiter.acquire(0), 1)  # the slot is free again
        return got

    assert asyncio.run(main()) == ["other"]


def test_limit_must_be_positive() -> None:
    with pytest.raises(ValueError):
        PriorityLimiter(0)
