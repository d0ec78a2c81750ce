# Two commands a new user needs: `make demo` and `make test`. Each sets itself up.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# Debian packages: OSMesa / EGL for offscreen rendering (libgl1 brings Mesa's DRI drivers,
# libxrender1 is loaded by pyglet when pyrender is imported) and venv; for the tests and
# benchmarks also a C compiler and Python headers (fast-bocpd, in the bench extra, ships no
# wheel).
APT_RUN := libosmesa6 libegl1 libegl-mesa0 libgl1 libxrender1 libglib2.0-0 python3-venv
APT_BUILD := gcc libc6-dev python3-dev
# `make demo` alone needs the package with its extras; any other goal the tests' and
# benchmarks' tools and peers too (an install with them serves the demo as well).
ifeq ($(strip $(MAKECMDGOALS)),demo)
EXTRAS := all
APT_PACKAGES := $(APT_RUN)
else
EXTRAS := all,dev,bench
APT_PACKAGES := $(APT_RUN) $(APT_BUILD)
endif
STAMP := $(VENV)/.installed-$(EXTRAS)
FULL_STAMP := $(VENV)/.installed-all,dev,bench

.PHONY: setup install test demo bench lint clean

setup: install

# One stamp per set of extras: `make demo` installs fewer, `make test` adds the rest.
install: pyproject.toml Makefile
	@for s in $(STAMP) $(FULL_STAMP); do \
	    [ -f $$s ] && [ $$s -nt pyproject.toml ] && [ $$s -nt Makefile ] && exit 0; done; \
	missing=""; for p in $(APT_PACKAGES); do \
	    dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	    if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	        echo "installing Debian packages:$$missing"; \
	        apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	            $$missing || exit 1; \
	    else echo "missing Debian packages:$$missing (run as root: apt-get install$$missing)"; fi; \
	fi; \
	set -e; [ -x $(BIN)/python ] || $(PYTHON) -m venv $(VENV); \
	$(BIN)/python -m pip install -q --upgrade pip; \
	$(BIN)/python -m pip install -q -e ".[$(EXTRAS)]"; \
	touch $(STAMP)

test: setup
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n 2 -q

demo: setup
	$(BIN)/pliss demo --out demo-out

bench: setup
	@for b in benchmarks/*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

lint: setup
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) demo-out .pytest_cache
