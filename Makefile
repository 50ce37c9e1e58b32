# FlowMotion: the README's two commands are `make demo` and `make test`; both install what is
# missing (scripts/setup.sh), build, and are fast when nothing changed.
PYTHON := /usr/bin/python3
BLENDER := blender
BUILD_DIR := build/native
JOBS := $(shell nproc)
CMAKE_FLAGS := -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$(PYTHON)
RUN_PYTHON := PYTHONPATH=$(CURDIR)/python $(PYTHON)
REFERENCE_DATA ?= $(or $(FLOWMOTION_REFERENCE_DATA),$(abspath $(CURDIR)/../shared/data/humanml3d-ref))

.PHONY: setup configure build test test-cpp test-python test-blender lint lint-python lint-cpp format demo addon model model-quick fuzz clean

setup:
	@bash scripts/setup.sh

$(BUILD_DIR)/CMakeCache.txt: | setup
	cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS)

configure: $(BUILD_DIR)/CMakeCache.txt

build: setup configure
	cmake --build $(BUILD_DIR) -j$(JOBS)

test: build
	PYTHON=$(PYTHON) BLENDER=$(BLENDER) bash scripts/run_tests.sh $(BUILD_DIR)

test-cpp: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure --no-tests=error

test-python: build
	$(RUN_PYTHON) -m pytest -q python/tests

test-blender: build
	$(BLENDER_RUN) --python blender_tests/run.py -- -q

lint: lint-python lint-cpp

# Style of every Python file (configuration: .flake8).
lint-python: setup
	$(PYTHON) -m flake8 python addon benchmarks scripts blender_tests setup.py

# Layout of every C++ file (configuration: .clang-format); `make format` rewrites them so.
CPP_SOURCES = $(shell find native \( -name '*.cpp' -o -name '*.hpp' -o -name '*.cpp.in' \) -not -path '*/regressions/*')

lint-cpp: setup
	@clang-format --dry-run --Werror $(CPP_SOURCES) && echo "lint-cpp: $(words $(CPP_SOURCES)) files formatted as .clang-format says"

format: setup
	clang-format -i $(CPP_SOURCES)

# Blender links libgomp itself, so OpenMP's wait policy must be in the environment when it starts:
# busy-waiting threads made generation 15 times slower on a loaded 2-core machine.
BLENDER_RUN := OMP_WAIT_POLICY=PASSIVE $(BLENDER) -b --factory-startup --python-exit-code 1

demo: build
	$(BLENDER_RUN) --python scripts/demo_blender.py -- --out demo

# The bundled default model from scratch (about 5 hours on this 2-core machine; models/README.md), and a small
# one for smoke tests (under 10 minutes). Both leave everything they make in build/.
model: build
	bash scripts/train_default_model.sh build/default-model
	cp build/default-model/target.pt models/flowmotion-default.pt
	cp build/default-model/one-pass.pt models/flowmotion-one-pass.pt
	cp build/default-model/evaluator.pt models/evaluator.pt

model-quick: build
	bash scripts/train_default_model.sh build/quick-model quick

# Each fuzzer (libFuzzer targets: clang; not part of `make test`) first on the inputs that once crashed it
# (native/tests/fuzz/regressions/TARGET), then FUZZ_SECONDS long from the small files fuzz_seeds writes,
# keeping what it finds in its corpus; then the Python input files' fuzzer in Blender (the add-on's prompts
# files besides the CLI's). docs/hardening.md has the counts of longer runs. A single allocation or resident
# memory beyond 2 GB (libFuzzer's limits) is a failure; a leak too, but LibTorch's own (the suppressions file).
FUZZ_SECONDS ?= 60
FUZZ_ENV := LSAN_OPTIONS=suppressions=$(CURDIR)/native/tests/fuzz/lsan_suppressions.txt
FUZZ_DIR := build/fuzz
FUZZ_TARGETS := bvh npy exr checkpoint

fuzz: setup
	cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DFLOWMOTION_BUILD_PYTHON=OFF
	cmake --build $(FUZZ_DIR) -j$(JOBS) --target fuzz_seeds $(addprefix fuzz_,$(FUZZ_TARGETS))
	$(FUZZ_DIR)/native/tests/fuzz/fuzz_seeds $(FUZZ_DIR)/corpus
	for target in $(FUZZ_TARGETS); do \
	  if [ -d native/tests/fuzz/regressions/$$target ]; then \
	    $(FUZZ_ENV) $(FUZZ_DIR)/native/tests/fuzz/fuzz_$$target native/tests/fuzz/regressions/$$target/* || exit 1; \
	  fi; \
	  $(FUZZ_ENV) $(FUZZ_DIR)/native/tests/fuzz/fuzz_$$target -max_total_time=$(FUZZ_SECONDS) -print_final_stats=1 \
	    -artifact_prefix=$(FUZZ_DIR)/crash-$$target- $(FUZZ_DIR)/corpus/$$target || exit 1; \
	done
	$(BLENDER_RUN) --python scripts/fuzz_input_files.py -- --seconds $(FUZZ_SECONDS)

addon: build
	$(PYTHON) addon/build_zip.py --out dist

clean:
	rm -rf build dist python/flowmotion/_native*.so
