"""Logging for stages: progress lines (what, how far, how long) to the rule's log."""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

LOGGER_NAME = "otmorph"


def stage_logger() -> logging.Logger:
    return logging.getLogger(LOGGER_NAME)


class Progress:
    """Logs ``what: done/total (elapsed s)`` for a loop over ``total`` items."""

    def __init__(self, what: str, total: int, logger: logging.Logger | None = None):
        self.what, self.total = what, total
        self.logger = logger or stage_logger()
        self.started = time.perf_counter()
        self.logger.info("%s: starting, %d items", what, total)

    def step(self, done: int, detail: str = "") -> None:
        elapsed = time.perf_counter() - self.started
        suffix = f" {detail}" if detail else ""
        self.logger.info(
            "%s: %d/%d done after %.2f s%s", self.what, done, self.total, elapsed, suffix
        )

    def every(self, interval: int) -> Callable[[int], None]:
        """A callback ``step(done)`` that logs every ``interval`` items and at the end."""

        def step(done: int) -> None:
            if done % interval == 0 or done == self.total:
                self.step(done)

        return step


def run_logged(
    log_path: str | Path | None,
    function: Callable[..., Any],
    *,
    errors_to_stderr: bool = True,
    **arguments,
) -> Any:
    """Run a stage function with the ``otmorph`` logger writing to ``log_path`` (and stderr).

    An exception is logged with its message (the clear part) and re-raised,
    so the workflow fails and the rule's log says why. ``errors_to_stderr``
    False leaves that line out of stderr (the CLI prints the error itself, once).
    """
    logger = stage_logger()
    logger.setLevel(logging.INFO)
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path is not None:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log_path, mode="w", encoding="utf-8"))
    formatter = logging.Formatter("%(levelname)s %(message)s")
    for handler in handlers:
        handler.setFormatter(formatter)
        logger.addHandler(handler)
    started = time.perf_counter()
    try:
        result = function(**arguments)
        logger.info("%s finished in %.2f s", function.__name__, time.perf_counter() - started)
        return result
    except Exception as error:
        if not errors_to_stderr:
            logger.removeHandler(handlers[0])
        if logger.handlers:  # with none, logging's last resort would print it to stderr
            logger.error("%s failed: %s", function.__name__, error)
        raise
    finally:
        for handler in handlers:
            logger.removeHandler(handler)
            handler.close()
