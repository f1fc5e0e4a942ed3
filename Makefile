# The two commands: `make demo` (the main job) and `make test` (every test).
# Both install what a fresh Debian 12 machine lacks and build what is missing.

BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
PYTHON_FILE := $(BUILD)/blender-python.txt
DEMO_OUT ?= $(BUILD)/demo

.PHONY: all deps build test test-native test-python demo bench examples clean

all: build

deps:
	@scripts/install-deps.sh

# Which Python Blender embeds, asked once and kept.
$(PYTHON_FILE): | deps
	@mkdir -p $(BUILD)
	@scripts/blender-python.sh > $@

build: deps $(PYTHON_FILE)
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPOPUP_BUILD_TESTS=ON -DPOPUP_BUILD_PYTHON=ON \
	  -DPOPUP_PYTHON=$$(cat $(PYTHON_FILE)) > $(BUILD)/cmake.log \
	  || { cat $(BUILD)/cmake.log; exit 1; }
	@cmake --build $(BUILD) -j $(JOBS) -- --no-print-directory

test: build
	@$(MAKE) --no-print-directory test-native test-python

test-native:
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-python:
	@$$(cat $(PYTHON_FILE)) -m pytest -q tests/python

# The demo designs a pop-up from a sample picture pair, paints it, checks it
# and prints its blueprint, and simulates and checks every hand-built example design. (The add-on
# makes it the full job: Blender scene, preview video, blueprint.)
DEMO_SOURCE ?= blend_samples/pictures/car.png
DEMO_TARGET ?= blend_samples/pictures/robot.png
demo: build
	@mkdir -p $(DEMO_OUT)/examples
	@$(BUILD)/popup-book solve $(DEMO_SOURCE) $(DEMO_TARGET) -o $(DEMO_OUT)/design.json --ground-collision
	@$(BUILD)/popup-book paint $(DEMO_OUT)/design.json -o $(DEMO_OUT)/design.json --dpi 150
	@$(BUILD)/popup-book check $(DEMO_OUT)/design.json > $(DEMO_OUT)/design.check.txt \
	  || { cat $(DEMO_OUT)/design.check.txt; exit 1; }
	@$(BUILD)/popup-book blueprint $(DEMO_OUT)/design.json -o $(DEMO_OUT)/blueprint.pdf --svg $(DEMO_OUT)/blueprint.svg --dpi 150
	@set -e; for design in blend_samples/designs/*.json; do \
	  name=$$(basename $$design .json); \
	  $(BUILD)/popup-book simulate $$design -o $(DEMO_OUT)/examples/$$name.json > /dev/null; \
	  $(BUILD)/popup-book check $(DEMO_OUT)/examples/$$name.json > $(DEMO_OUT)/examples/$$name.check.txt \
	    || { cat $(DEMO_OUT)/examples/$$name.check.txt; exit 1; }; \
	done
	@echo "demo: the designed pop-up is $(DEMO_OUT)/design.json (textures in $(DEMO_OUT)/design_textures/,"
	@echo "      check report $(DEMO_OUT)/design.check.txt, blueprint $(DEMO_OUT)/blueprint.pdf and .svg);"
	@echo "      the examples, simulated and checked, are in $(DEMO_OUT)/examples/"

# Solver speed and energy on the benchmark cases (the paper preset capped).
PAPER_LIMIT ?= 60
bench: build
	@$$(cat $(PYTHON_FILE)) scripts/bench.py $(BUILD)/popup-book $(BUILD)/bench --paper-limit $(PAPER_LIMIT)

# Regenerates the example designs from scripts/example_designs.py.
examples: build
	@$$(cat $(PYTHON_FILE)) scripts/example_designs.py $(BUILD)/popup-book .

clean:
	rm -rf $(BUILD) addon/popup_book/_popup_native*.so
