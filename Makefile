# RotoMill: the two set-up commands of the README.
#   make demo   installs what is missing, builds Release, plans the bundled kitten into out/demo/
#   make test   installs what is missing, builds, runs the whole ctest suite
# SPDX-License-Identifier: GPL-3.0-or-later
BUILD ?= build
JOBS ?= 2
CTEST_TIMEOUT ?= 1500

.PHONY: all setup build demo test test-sanitize test-regression clean

all: build

setup:
	@bash scripts/setup.sh

build: setup
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release > $(BUILD).configure.log 2>&1 || (cat $(BUILD).configure.log; exit 1)
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/app/rotomill plan data/kitten.obj -o out/demo

# The default suite (label "unit"), then the long real-model regression (label "regression"),
# then the modules' tests built with AddressSanitizer and UndefinedBehaviorSanitizer.
test: build
	cd $(BUILD) && ctest -L unit --output-on-failure -j $(JOBS) --timeout $(CTEST_TIMEOUT)
	cd $(BUILD) && ctest -L regression --output-on-failure --timeout $(CTEST_TIMEOUT)
	JOBS=$(JOBS) scripts/sanitize.sh

test-sanitize: setup
	JOBS=$(JOBS) scripts/sanitize.sh

clean:
	rm -rf $(BUILD) $(BUILD).configure.log build-san build-san.configure.log out
