"""Where engines' own log messages go: a run's output folder, never the working folder.

MuJoCo writes ``MUJOCO_LOG.TXT`` into the current directory for every warning unless a handler is installed; a
backend installs ``engine_message`` as its handler instead. ``egbench run`` and ``egbench data generate`` name the
folder with ``logs_in`` (an environment variable, so that pool workers inherit it): messages are appended to
``<folder>/engines.log``; without a folder they go to Python's logging (``egbench.engines``)."""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from pathlib import Path

LOG_DIR_ENV = "EGBENCH_LOG_DIR"
LOG_FILE = "engines.log"


@contextlib.contextmanager
def logs_in(folder: Path) -> Iterator[Path]:
    """Engines' messages of this process and the workers it starts go to ``folder/engines.log`` inside the block."""
    previous = os.environ.get(LOG_DIR_ENV)
    os.environ[LOG_DIR_ENV] = str(Path(folder).resolve())
    try:
        yield Path(folder) / LOG_FILE
    finally:
        if previous is None:
            os.environ.pop(LOG_DIR_ENV, None)
        else:
            os.environ[LOG_DIR_ENV] = previous


def engine_message(engine: str, message: str) -> None:
    """One message of an engine: appended to the run's engines.log, or logged where no run folder is set."""
    message = message.strip()
    folder = os.environ.get(LOG_DIR_ENV)
    if folder:
        try:
            with open(Path(folder) / LOG_FILE, "a", encoding="utf-8") as log:
                log.write(f"{engine} [pid {os.getpid()}]: {message}\n")
            return
        except OSError:
            pass
    logging.getLogger("egbench.engines").warning("%s: %s", engine, message)
