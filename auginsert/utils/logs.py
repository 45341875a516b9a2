"""A workflow job's logging: everything it logs goes to its Snakemake ``log:`` file.

robosuite attaches its own console handler to the ``robosuite_logs`` logger when it is first
imported and then logs every controller load (two lines per env); at laptop scale that is
thousands of lines in the terminal. :func:`job_logging` imports robosuite with stderr pointed at the
log file (so its import-time warnings land there), drops that console handler, keeps robosuite's
warnings and errors only, and lets them propagate to the root logger, which writes to the same file.
"""

from __future__ import annotations

import contextlib
import logging
import pathlib

ROBOSUITE_LOGGER = "robosuite_logs"


def job_logging(path: str | pathlib.Path, robosuite: bool = True) -> None:
    """Send the root logger (INFO) and, with ``robosuite``, robosuite's logger to ``path``.

    Call it before anything imports robosuite, or its import-time warnings reach the terminal.
    """
    logging.basicConfig(
        filename=path, level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s", force=True
    )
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
