"""A workflow job's logging: everything it logs goes to its Snakemake ``log:`` file.

robosuite attaches its own console handler to the ``robosuite_logs`` logger when it is first
imported and then logs every controller load (two lines per env); at laptop scale that is
thousands of lines in the terminal. :func:`job_logging` imports robosuite with stderr pointed at the
log file (so its import-time warnings land there), drops that console handler, keeps robosuite's
warnings and errors only, and lets them propagate to the root logger, which writes to the same file.
An uncaught exception is logged there with its traceback too (the file Snakemake names when a job
fails); the terminal gets one line with the error and the log's path.
"""

from __future__ import annotations

import contextlib
import logging
import pathlib
import sys

ROBOSUITE_LOGGER = "robosuite_logs"


def job_logging(path: str | pathlib.Path, robosuite: bool = True) -> None:
    """Send the root logger (INFO) and, with ``robosuite``, robosuite's logger to ``path``.

    Call it before anything imports robosuite, or its import-time warnings reach the terminal.
    """
    logging.basicConfig(
        filename=path, level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s", force=True
    )
    sys.excepthook = _log_uncaught(path)
    if not robosuite:
        return
    with open(path, "a") as log, contextlib.redirect_stderr(log):
        import robosuite as _  # noqa: F401  (creates robosuite's logger and its console handler)
    logger = logging.getLogger(ROBOSUITE_LOGGER)
    for handler in list(logger.handlers):
        if type(handler) is logging.StreamHandler:
            logger.removeHandler(handler)
    logger.setLevel(logging.WARNING)
    logger.propagate = True


def _log_uncaught(path: str | pathlib.Path):
    def hook(kind, err, tb) -> None:
        logging.getLogger("auginsert").critical("the job failed", exc_info=(kind, err, tb))
        logging.shutdown()
        sys.stderr.write(f"{kind.__name__}: {err}\n(traceback in {path})\n")

    return hook
