# Set-up and main entry points. Every target builds the virtual environment itself.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint venv gl clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first and pinned: the CPU build; an unpinned torch pulls a multi-GB CUDA build
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[dev,view]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/twin fly

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# MuJoCo renders `twin fly --video` (and its tests) offscreen with Mesa's OSMesa, a Debian
# package.  grep reads all of ldconfig's output (no -q): an early exit would fail the pipe.
gl:
	@ldconfig -p | grep libOSMesa >/dev/null || { apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libosmesa6; }

test: $(STAMP) gl lint
	$(BIN)/pytest

clean:
	rm -rf $(VENV) runs
