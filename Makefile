# pneupass: `make run` (regenerate + amplifier demo) and `make test` do all set-up themselves.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup generate check-generated run test bench firmware clean

setup: $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

generate: $(STAMP)
	$(VENV)/bin/pneupass generate

check-generated: $(STAMP)
	$(VENV)/bin/pneupass check-generated

run: $(STAMP)
	$(VENV)/bin/pneupass generate
	$(VENV)/bin/pneupass demo

test: $(STAMP)
	$(PY) -m pytest

clean:
	rm -rf build out .pytest_cache
