"""A task function for ``run_grid``'s process pool that SIGKILLs its own worker before running
a run, as ``kill -KILL`` or the out-of-memory killer would (issue 23): a test puts it in place
of ``runner._execute``; the spawned workers import it by name (module level, so it pickles).

``INTERROBOT_TEST_KILLS`` names a folder: each kill leaves a file there, and workers kill
themselves while fewer than ``INTERROBOT_TEST_MAX_KILLS`` files exist."""

from __future__ import annotations

import os
import signal

from interrobot.engine import runner

_EXECUTE = runner._execute  # the real one (imported before a test replaces it)


def execute(root: str, task, cards: tuple = (), plugins: tuple = ()) -> list[tuple]:
    folder = os.environ["INTERROBOT_TEST_KILLS"]
    most = int(os.environ["INTERROBOT_TEST_MAX_KILLS"])
    if task[0] == "run":
        for i in range(most):
            try:
                fd = os.open(os.path.join(folder, f"kill{i}"), os.O_CREAT | os.O_EXCL)
            except FileExistsError:
                continue
            os.close(fd)
            os.kill(os.getpid(), signal.SIGKILL)
    return _EXECUTE(root, task, cards, plugins)
