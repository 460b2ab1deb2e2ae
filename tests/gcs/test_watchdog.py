"""The loop watchdog: a callback that holds ground control's event loop is logged with how long
and where; a loop that keeps turning logs nothing."""

from __future__ import annotations

import asyncio
import logging
import time

import pytest

from gcs._watchdog import LoopWatchdog


def hold_the_loop(seconds: float) -> None:
    time.sleep(seconds)  # what a quadratic merge of two large fires did, for 8 s


def test_a_held_loop_is_logged_with_how_long_and_where(caplog: pytest.LogCaptureFixture) -> None:
    async def main() -> LoopWatchdog:
        watchdog = LoopWatchdog(asyncio.get_running_loop(), threshold_s=0.2, interval_s=0.05)
        watchdog.start()
        await asyncio.sleep(0.1)
        hold_the_loop(0.7)
        await asyncio.sleep(0.2)
        watchdog.stop()
        return watchdog

    with caplog.at_level(logging.WARNING, logger="gcs"):
        watchdog = asyncio.run(main())
    said = [r.getMessage() for r in caplog.records if "event loop was held" in r.getMessage()]
    assert len(said) == 1 and watchdog.stalls == 1
    assert "hold_the_loop (test_watchdog.py:" in said[0]
    assert 0.6 <= watchdog.longest_s < 2.0


def test_a_loop_that_keeps_turning_logs_nothing(caplog: pytest.LogCaptureFixture) -> None:
    async def main() -> LoopWatchdog:
        watchdog = LoopWatchdog(asyncio.get_running_loop(), threshold_s=0.5, interval_s=0.05)
        watchdog.start()
        for _ in range(20):
            hold_the_loop(0.01)  # short callbacks, as ground control's are
            await asyncio.sleep(0.02)
        watchdog.stop()
        return watchdog

    with caplog.at_level(logging.WARNING, logger="gcs"):
        watchdog = asyncio.run(main())
    assert watchdog.stalls == 0
    assert not [r for r in caplog.records if "event loop was held" in r.getMessage()]
