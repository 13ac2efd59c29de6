"""A pool worker's initializer: exit when the service process that spawned it is gone (killed, crashed).

A spawned ProcessPoolExecutor worker holds both ends of its call queue's pipe, so it never sees
end-of-file when its parent dies: without this it would wait for work for ever, holding its
inherited stdout and stderr open (and with them whatever pipeline started the service).
"""
from __future__ import annotations

import os
import threading
import time


def exit_with_parent(interval_s: float = 0.5) -> None:
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(interval_s)
            if os.getppid() != parent:
                os._exit(0)

    threading.Thread(target=watch, name="kiwi-parent-watch", daemon=True).start()
