# The software of every rule, for `snakemake --sdm conda` on machines without `make setup`
# (the tested setup is `make setup`: a venv with requirements/lock.txt). Headless rendering also
# needs the system EGL/OSMesa libraries that scripts/setup.sh installs with apt.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../requirements/lock.txt
      - -e ../..
