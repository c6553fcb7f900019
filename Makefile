# facer: `make demo` renders the emotion tour on the built-in face; `make test` runs the suite.
# Both create .venv, install the package and the offscreen GL libraries when missing.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.facer-installed
OUT    ?= out

.PHONY: all demo test bench gallery fuzz sysdeps install clean

all: test

$(PY):
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "error: facer needs Python >= 3.11; got $$($(PYTHON) --version 2>&1). Set PYTHON=..." >&2; exit 1; }
	$(PYTHON) -m venv $(VENV) || { echo "error: '$(PYTHON) -m venv' failed: install python3-venv" >&2; exit 1; }

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	@touch $@

install: $(STAMP)

sysdeps:
	@bash scripts/ensure-offscreen-gl.sh

demo: $(STAMP) sysdeps
	$(VENV)/bin/facer play clips/emotion_tour.toml -o $(OUT)/emotion_tour.mp4

test: $(STAMP) sysdeps
	$(PY) -m pytest -q

bench: $(STAMP) sysdeps
	$(PY) bench/core.py
	@for b in bench/*.py; do [ "$$b" = bench/core.py ] || $(PY) $$b; done

fuzz: $(STAMP)
	$(PY) tests/fuzz/harness.py --mutants $${MUTANTS:-10000}

gallery: $(STAMP) sysdeps
	$(VENV)/bin/facer gallery -o $(OUT)/gallery

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache build *.egg-info
