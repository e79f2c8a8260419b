# The project's commands (see README.md): setup, test, demo, bench.
# make tracks what changed, so a second `make setup` with nothing changed does nothing.

VENV := .venv
VENV_STAMP := $(VENV)/.installed
BUILD_STAMP := install/.built
APP_STAMP := tests/foxglove_app/node_modules/.installed
SOURCES := $(shell find src -type f -not -path '*/__pycache__/*' -not -path '*/.pytest_cache/*' -not -name '*.pyc')

.PHONY: setup test demo bench soak lint clean

setup: $(BUILD_STAMP) $(APP_STAMP)

$(VENV_STAMP): requirements.txt constraints.txt scripts/setup_venv.sh scripts/fix_cmake_paths.py
	scripts/setup_venv.sh $(VENV)
	touch $@

$(BUILD_STAMP): $(VENV_STAMP) $(SOURCES) colcon.meta scripts/build.sh
	scripts/build.sh
	touch $@

# Foxglove Studio, for the test that opens dock_viz's layout in it.
$(APP_STAMP): tests/foxglove_app/package.json tests/foxglove_app/package-lock.json scripts/setup_foxglove_app.sh
	scripts/setup_foxglove_app.sh

test: setup
	scripts/run_tests.sh
	scripts/run_stock_tests.sh -q

demo: setup
	scripts/run_demo.sh $(ARGS)

bench: setup
	scripts/run_bench.sh $(ARGS)

soak: setup
	scripts/run_soak.sh $(ARGS)

lint: setup
	scripts/run_tests.sh tests/test_lint.py

clean:
	rm -rf build install log results
