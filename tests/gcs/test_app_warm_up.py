"""Ground control loads its planners' compiled kernels before it reports itself up.

Measured before: the first dispatch took 2.0-2.5 s of wall time loading them (40-75 s of
drill time at 20x before the first vehicle left). Checked in a fresh interpreter, where nothing
else has loaded them yet.
"""

from __future__ import annotations

import json
import subprocess
import sys

_PROBE = """
import json
from planners import _kernels as k
def loaded():
    return [len(k.jps_kernel.signatures), len(k.jps_plus_kernel.signatures),
            len(k.astar_kernel.signatures)]
before = loaded()
from gcs._app import warm_up
warm_up("auto")
print(json.dumps({"before": before, "after": loaded()}))
"""


def test_warm_up_loads_the_uniform_jps_plus_and_the_weighted_kernels() -> None:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, timeout=300, check=True
    )
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen["before"] == [0, 0, 0]
    assert all(n >= 1 for n in seen["after"]), seen
