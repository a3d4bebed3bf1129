# pneupass: `make run` (regenerate + amplifier demo) and `make test` do all set-up themselves.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup generate check-generated run test bench firmware fuzz clean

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

# float32 C on QEMU's Cortex-M4F (mps2-an386): one JSON report per generated model
firmware: $(STAMP)
	@set -e; for m in $(patsubst generated/%/manifest.json,%,$(wildcard generated/*/manifest.json)); do \
	  $(VENV)/bin/pneupass firmware $$m; done
	$(PY) -m bench.tele_scaling --no-callgrind --out build/tele_scaling_firmware.json --plot build/tele_scaling_firmware.png

# 1e6 fuzzed controller_step calls per model and flavour under ASan + UBSan; the closed loop under
# ASan + UBSan and valgrind (fuzz/run.py, docs/campaigns.md); `make test` runs a short one
fuzz: $(STAMP)
	$(PY) fuzz/run.py --calls 1000000 --loop-duration 8

# performance side by side (docs/performance.md); writes bench/results.json; the teleoperator's
# cost for N = 1..8 slaves (bench/tele_scaling.py) writes bench/tele_scaling.json and .png
bench: $(STAMP)
	$(VENV)/bin/pneupass bench
	$(PY) -m bench.tele_scaling

clean:
	rm -rf build out .pytest_cache
