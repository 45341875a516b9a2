# The three commands of the README, plus helpers.
.PHONY: setup setup-lerobot smoke run test test-lerobot report readme-results bench gallery lint

setup:  ## system packages + .venv with everything pinned
	bash scripts/setup.sh

setup-lerobot:  ## opt-in: .venv-lerobot (Python >= 3.12, lerobot[dataset] 0.6.1) for the LeRobot export and policies
	bash scripts/setup_lerobot.sh

smoke:  ## the whole workflow at the smoke scale: every stage and figure in minutes (first contact, CI)
	.venv/bin/snakemake --cores 2 --config scale=smoke

run:  ## the whole workflow at the default (laptop) scale
	.venv/bin/snakemake --cores 2

test:  ## the test suite (CPU)
	.venv/bin/pytest -q

test-lerobot:  ## opt-in: the LeRobot export read back by LeRobot's own loader (needs make setup-lerobot)
	.venv/bin/pytest -q -m lerobot tests/lerobot

report:  ## the results view: figures, learning curves, findings and tables in one HTML file (REPORT_TARGETS="all policy_heads" adds an experiment outside all)
	.venv/bin/snakemake --report report.html $(REPORT_TARGETS)

readme-results:  ## copy the finished default run's figures and findings into docs/results and the README
	.venv/bin/python scripts/readme_results.py results

bench:  ## env speed against robosuite's TwoArmPegInHole
	.venv/bin/python benchmarks/env_speed.py

gallery:  ## README picture
	.venv/bin/auginsert gallery docs/gallery.png

lint:  ## ruff, snakefmt and snakemake --lint (also run by make test: tests/test_lint.py)
	.venv/bin/ruff check auginsert tests benchmarks scripts workflow
	.venv/bin/ruff format --check auginsert tests benchmarks scripts workflow
	.venv/bin/snakefmt --check Snakefile workflow/rules
	.venv/bin/snakemake --lint
