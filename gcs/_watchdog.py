"""A watchdog on ground control's event loop: a stall long enough to matter is logged, with
where the loop was held.

Everything ground control does for a vehicle in flight runs on one loop: a mission upload's
reply to each MISSION_REQUEST, heartbeats, replans. A vehicle cancels an upload whose next item
is 8 s late in its own clock (0.8 s of the wall at a 10x SITL speed-up), so a callback that
holds the loop for a second loses uploads, and nothing else says so. At forest scale one such
callback (a merge of two large fires, quadratic then) held it for 8 s; a thread that pinged the
loop and read the loop thread's stack while it waited found it at once.

The thread asks the loop to answer every ``interval_s``; when an answer is ``threshold_s`` late
it notes the loop thread's innermost frames, and when the answer comes it logs one WARNING with
the stall's length and those frames. It touches nothing of ground control's state and takes no
lock: a callback handed to the loop, and ``sys._current_frames()``.
"""

from __future__ import annotations

import asyncio
import logging
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field

log = logging.getLogger("gcs")

THRESHOLD_S = 0.5
INTERVAL_S = 0.1


@dataclass
class LoopWatchdog:
    """Watch ``loop`` (the running one, from the thread that runs it) until :meth:`stop`.

    ``stalls`` counts the stalls logged; ``longest_s`` is the longest.
    """

    loop: asyncio.AbstractEventLoop
    threshold_s: float = THRESHOLD_S
    interval_s: float = INTERVAL_S
    stalls: int = 0
    longest_s: float = 0.0
    _thread: threading.Thread | None = field(default=None, repr=False)
    _stop: threading.Event = field(default_factory=threading.Event, repr=False)
    _loop_thread: int = field(default=0, repr=False)

    def start(self) -> None:
        self._loop_thread = threading.get_ident()
        self._thread = threading.Thread(target=self._watch, name="gcs-loop-watchdog", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2 * self.threshold_s + self.interval_s)

    def _watch(self) -> None:
        while not self._stop.wait(self.interval_s):
            answered = threading.Event()
            asked = time.monotonic()
            try:
                self.loop.call_soon_threadsafe(answered.set)
            except RuntimeError:  # the loop has closed
                return
            if answered.wait(self.threshold_s):
                continue
            where = self._where()
            while not answered.wait(self.interval_s):
                if self._stop.is_set() or self.loop.is_closed():
                    return
            held = time.monotonic() - asked
            self.stalls += 1
            self.longest_s = max(self.longest_s, held)
            log.warning(
                "ground control's event loop was held %.1f s (vehicle links wait meanwhile) "
                "at %s", held, where,
            )  # fmt: skip

    def _where(self) -> str:
        frame = sys._current_frames().get(self._loop_thread)
        if frame is None:
            return "an unknown place"
        stack = traceback.extract_stack(frame)[-3:]
        return " <- ".join(f"{f.name} ({f.filename.rsplit('/', 1)[-1]}:{f.lineno})"
                           for f in reversed(stack))  # fmt: skip
