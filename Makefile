# ftcas: `make demo` and `make test` work on a fresh clone (python3 >= 3.11, gcc, make).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.ftcas-installed

.PHONY: demo test bench clean

# (re-)install when the virtual environment is missing or pyproject.toml is newer than the stamp
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e ".[test]"
	touch $@

demo: $(STAMP)
	$(BIN)/ftcas demo

# two workers (the CI machine's cores), each test file on one of them so that its fixtures are built once
TEST_WORKERS ?= 2
test: export FTCAS_OPT = -O1
test: $(STAMP)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

bench: $(STAMP)
	$(BIN)/ftcas bench compile
	$(BIN)/ftcas bench step

# build outputs only; `rm -rf .venv` for a fresh environment
clean:
	rm -rf build out .pytest_cache .hypothesis *.egg-info
	find . -name __pycache__ -type d -not -path "./$(VENV)/*" -prune -exec rm -rf {} +
