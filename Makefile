# The two commands of the README: `make demo` (the main job) and `make test`. Both bootstrap .venv on first use.
PY := .venv/bin/python
export MPLBACKEND ?= Agg

.PHONY: venv demo test bench
venv:
	@bash scripts/bootstrap.sh

demo: venv
	$(PY) train.py

test: venv
	$(PY) -m pytest -q

bench: venv
	$(PY) -m bench
