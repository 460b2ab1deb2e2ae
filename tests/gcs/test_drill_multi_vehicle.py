"""A drill (every part its own process) with one fire too large for one pump: both rovers are
sent to it, each to its own side, both pump, and the drill ends with the fire out; the report
names both as the vehicles that fought it, and the recording shows both pumps running."""

from __future__ import annotations

import json
from pathlib import Path

from logs import read_messages
from tests.gcs.test_drill_e2e import _check_report, _drill

# An 8 x 8 block burning at once, and the bundled scenario's pump: it reaches 60 m (6 cells:
# about 57 cells from the fire's edge, so the block takes two vehicles); it runs a third of a
# fire step at each stop, so the vehicles move on to what still burns sooner.
BLOCK = [(x, y) for x in range(12, 20) for y in range(12, 20)]
IGNITIONS = "\n".join(f"[[ignitions]]\ncell = [{x}, {y}]\nat_s = 5.0\n" for x, y in BLOCK)
SCENARIO = f"""
name = "one-large-fire"
seed = 3
speedup = 40.0
duration_s = 3600.0
planner = "astar"

[map]
generate = {{ width = 40, height = 40, seed = 5, obstacle_density = 0.05 }}
origin = [-35.363261, 149.165230]
cell_size_m = 10.0

[base]
cell = [2, 2]

[[vehicles]]
cell = [2, 2]

[[vehicles]]
cell = [4, 2]

{IGNITIONS}

[wind]
speed_m_s = 0.0
from_deg = 0.0

[fire]
step_s = 180.0
burn_time_s = 180.0

[pump]
reach_m = 60.0
extinguish_time_s = 5.0
pumping_s = 60.0
"""


def test_two_rovers_fight_one_large_fire_and_both_pump(tmp_path: Path) -> None:
    scenario = tmp_path / "large.toml"
    scenario.write_text(SCENARIO)
    done, report = _drill(tmp_path / "run", "--scenario", str(scenario))
    assert done.returncode == 0, done.stdout[-3000:]
    _check_report(report, tmp_path / "run")
    # The block is one fire: its first incident is the first dispatched.
    first = min(report["incidents"], key=lambda i: i["dispatched_s"])
    assert sorted(first["vehicles"]) == [1, 2], first
    assert sorted(first["vehicles_sent"]) == [1, 2], first
    # In the table the drill prints, the incident's vehicles column names both.
    assert any(line.split()[:3] in (["F1", "out", "1,2"], ["F1", "out", "2,1"])
               for line in done.stdout.splitlines()), done.stdout[-3000:]  # fmt: skip
    pumped: set[int] = set()
    for msg in read_messages(tmp_path / "run" / "drill.mcap"):
        if "/sim/vehicles/" in msg.channel.topic:
            state = json.loads(msg.data)
            if state["pump_on"]:
                pumped.add(state["sysid"])
    assert pumped == {1, 2}
