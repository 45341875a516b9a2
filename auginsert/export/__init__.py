"""export: a workflow dataset in another framework's format (opt-in; not part of ``all``).

:mod:`auginsert.export.lerobot_dataset` writes ``results/augment/<set>/dataset.hdf5`` as a
LeRobotDataset v3.0 with LeRobot's own writer. It runs in the opt-in LeRobot environment
(``make setup-lerobot``: ``.venv-lerobot``, Python >= 3.12) and imports nothing of this package,
so it runs by its path; the rule ``export_lerobot`` (target ``lerobot``) runs it so.
"""
