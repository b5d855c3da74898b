"""A task function for ``run_grid``'s process pool that SIGKILLs its own worker before running
a run, as ``kill -KILL`` or the out-of-memory killer would (issue 23): a test puts it in place
of ``runner._execute``; the spawned workers import it by name (module level, so it pickles).

``INTERROBOT_TEST_KILLS`` names a folder: each kill leaves a file there (listing the PIDs of
the killed worker's pool), and workers kill themselves while fewer than
``INTERROBOT_TEST_MAX_KILLS`` files exist, at most one per pool: a worker listed in the last
kill's file belongs to that pool and does not kill itself too."""

from __future__ import annotations

import os
import signal

import psutil

from interrobot.engine import runner

_EXECUTE = runner._execute  # the real one (imported before a test replaces it)


def execute(root: str, task, cards: tuple = (), plugins: tuple = ()) -> list[tuple]:
    if task[0] == "run":
        most = int(os.environ["INTERROBOT_TEST_MAX_KILLS"])
        _maybe_die(os.environ["INTERROBOT_TEST_KILLS"], most)
    return _EXECUTE(root, task, cards, plugins)


def _maybe_die(folder: str, most: int) -> None:
    me = os.getpid()
    for i in range(most):
        marker = os.path.join(folder, f"kill{i}")
        if os.path.exists(marker):
            with open(marker) as f:
                if str(me) in f.read().split():
                    return  # this worker's pool has had its kill
            continue
        tmp = f"{marker}.{me}"
        with open(tmp, "w") as f:  # the pool's workers: this one and its siblings
            f.write(" ".join(str(c.pid) for c in psutil.Process().parent().children()))
        try:
            os.link(tmp, marker)  # atomic, and only one worker wins
        except FileExistsError:
            continue
        finally:
            os.remove(tmp)
        os.kill(me, signal.SIGKILL)
