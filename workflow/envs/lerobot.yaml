# The LeRobot environment of the export_lerobot rule, for `snakemake --sdm conda` (then set
# export.lerobot.python: python). The tested setup is `make setup-lerobot`: .venv-lerobot with
# requirements/lerobot-lock.txt.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.12
  - pip
  - pip:
      - -r ../../requirements/lerobot-lock.txt
