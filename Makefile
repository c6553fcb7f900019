# facer: `make demo` renders the emotion tour on the built-in face; `make test` runs the suite.
# Both create .venv, install the package and the offscreen GL libraries when missing
# (and chromium, which the studio's browser tests drive, and the node glTF consumers in .node/).

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.facer-installed
OUT    ?= out

# glTF consumers the tests play exports in (Khronos glTF-Validator, three.js), in .node/
NODE_DIR   := .node
NODE_STAMP := $(NODE_DIR)/.facer-installed
NODE_PKGS  := gltf-validator@2.0.0-dev.3.10 three@0.187.0

.PHONY: all demo test bench gallery fuzz sysdeps browser install node-tools clean

all: test

$(PY):
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "error: facer needs Python >= 3.11; got $$($(PYTHON) --version 2>&1). Set PYTHON=..." >&2; exit 1; }
	$(PYTHON) -m venv $(VENV) || { echo "error: '$(PYTHON) -m venv' failed: install python3-venv" >&2; exit 1; }

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,studio,dask]'
	@touch $@

install: $(STAMP)

$(NODE_STAMP): Makefile
	@command -v node >/dev/null && command -v npm >/dev/null || \
	  { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	      apt-get update -q && apt-get install -y -q nodejs npm; \
	    else echo "error: the glTF tests need node and npm: install nodejs and npm" >&2; exit 1; fi; }
	npm install -q --prefix $(NODE_DIR) --no-audit --no-fund --no-save $(NODE_PKGS)
	@touch $@

node-tools: $(NODE_STAMP)

sysdeps:
	@bash scripts/ensure-offscreen-gl.sh

browser:
	@bash scripts/ensure-chromium.sh

demo: $(STAMP) sysdeps
	$(VENV)/bin/facer play clips/emotion_tour.toml -o $(OUT)/emotion_tour.mp4

test: $(STAMP) sysdeps browser node-tools
	$(PY) -m pytest -q

bench: $(STAMP) sysdeps
	$(PY) bench/core.py
	@for b in bench/*.py; do [ "$$b" = bench/core.py ] || $(PY) $$b; done

fuzz: $(STAMP)
	$(PY) tests/fuzz/harness.py --mutants $${MUTANTS:-10000}

gallery: $(STAMP) sysdeps
	$(VENV)/bin/facer gallery -o $(OUT)/gallery

clean:
	rm -rf $(VENV) $(OUT) $(NODE_DIR) .pytest_cache build *.egg-info
