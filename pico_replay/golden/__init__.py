"""The golden-log regression suite: reference logs pinned to a commit, checked by open-loop replay
through the working tree's stack, updated deliberately, and the behaviour they cover.

* :mod:`~pico_replay.golden.suite` — discovery and provenance of golden logs
* :mod:`~pico_replay.golden.check` — check one log (replay + diff under its tolerance file)
* :mod:`~pico_replay.golden.runners` — check a suite serially, in processes or as Ray tasks
* :mod:`~pico_replay.golden.update` — re-replay (default) or re-simulate references, staged
* :mod:`~pico_replay.golden.add` — record a new golden log with tolerances and a README line
* :mod:`~pico_replay.golden.coverage` — FSM states/transitions and planner edges exercised
* :mod:`~pico_replay.golden.pytest_plugin` — ``pytest --pico-golden DIR``

The submodules are imported on use (the pytest plugin must stay cheap to load).
"""

from __future__ import annotations
