# The two commands: `make demo` (the main job) and `make test` (every test).
# Both install what a fresh Debian 12 machine lacks and build what is missing.

BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
PYTHON_FILE := $(BUILD)/blender-python.txt
DEMO_OUT ?= $(BUILD)/demo
BLENDER ?= blender

.PHONY: all deps build test test-native test-python test-blender demo samples bench examples install-addon \
	addon-zip clean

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
	@$(MAKE) --no-print-directory test-native test-python test-blender

test-native:
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-python:
	@$$(cat $(PYTHON_FILE)) -m pytest -q tests/python

# The add-on's tests, run by pytest inside Blender (tests/blender/run.py).
test-blender:
	@$(BLENDER) -b --factory-startup --python-exit-code 1 -P tests/blender/run.py

# The add-on with its native module: into the user's Blender (enabled), or
# as a zip to install from Blender's preferences.
install-addon: build
	@scripts/install-addon.sh $(BLENDER)

addon-zip: build
	@$$(cat $(PYTHON_FILE)) scripts/addon_zip.py $(BUILD)/popup_book.zip

# The demo runs the whole job headless on a sample pair (car to robot): the
# Blender scene, the design with its motion and textures, the preview video
# and the blueprint; then it simulates and checks every hand-built example.
DEMO_SOURCE ?= blend_samples/pictures/car.png
DEMO_TARGET ?= blend_samples/pictures/robot.png
DEMO_RENDER ?= --frames 36 --resolution 320x240 --samples 8
demo: build
	@mkdir -p $(DEMO_OUT)/examples
	@BLENDER=$(BLENDER) scripts/popup-headless.sh $(DEMO_SOURCE) $(DEMO_TARGET) --out $(DEMO_OUT) --ground-collision \
	  $(DEMO_RENDER)
	@$(BUILD)/popup-book check $(DEMO_OUT)/design.json > $(DEMO_OUT)/design.check.txt \
	  || { cat $(DEMO_OUT)/design.check.txt; exit 1; }
	@set -e; for design in blend_samples/designs/*.json; do \
	  name=$$(basename $$design .json); \
	  $(BUILD)/popup-book simulate $$design -o $(DEMO_OUT)/examples/$$name.json > /dev/null; \
	  $(BUILD)/popup-book check $(DEMO_OUT)/examples/$$name.json > $(DEMO_OUT)/examples/$$name.check.txt \
	    || { cat $(DEMO_OUT)/examples/$$name.check.txt; exit 1; }; \
	done
	@echo "demo: in $(DEMO_OUT)/: popup.blend (open it in Blender), design.json (textures in design_textures/),"
	@echo "      preview.mp4, blueprint.pdf, blueprint.svg, design.check.txt; the examples, simulated and"
	@echo "      checked, are in $(DEMO_OUT)/examples/"

# Regenerates blend_samples/<pair>/: inputs, .blend, preview video, blueprint.
samples: build
	@BLENDER=$(BLENDER) $$(cat $(PYTHON_FILE)) scripts/make_samples.py

# Solver speed and energy on the benchmark cases (the paper preset capped).
PAPER_LIMIT ?= 60
bench: build
	@$$(cat $(PYTHON_FILE)) scripts/bench.py $(BUILD)/popup-book $(BUILD)/bench --paper-limit $(PAPER_LIMIT)

# Regenerates the example designs from scripts/example_designs.py.
examples: build
	@$$(cat $(PYTHON_FILE)) scripts/example_designs.py $(BUILD)/popup-book .

clean:
	rm -rf $(BUILD) addon/popup_book/_popup_native*.so
