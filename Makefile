# pf_tracker: the two commands a newcomer needs are `make demo` and `make test`.
# The catkin workspace lives outside the source tree's tracked files: $(WS)/src/pf_tracker -> this repo.
WS      ?= $(CURDIR)/.ws
JOBS    ?= 2
# Debian's ROS python lives in /usr/bin/python3; a pyenv python first on PATH lacks catkin_pkg.
export PATH := /usr/bin:/bin:$(PATH)
export ROS_HOME ?= $(WS)/ros_home
export ROS_LOG_DIR ?= $(WS)/ros_home/log
# Experiment reports of `make test` stay inside this workspace (two clones never share one).
export PF_REPORT_DIR ?= $(WS)/test_report
# Third-party AR.Drone clients (install_deps.sh installs them here; test_third_party_clients runs them).
export PF_THIRD_PARTY_DIR ?= $(WS)/third_party
# RelWithDebInfo with line tables only (-g1): gdb and sanitizer backtraces still name file and line, and a
# fresh build takes ~28 % less compile time than with full debug info (-g).
CATKIN_ARGS = -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
              -DCMAKE_CXX_FLAGS_RELWITHDEBINFO='-O2 -g1 -DNDEBUG' -DCATKIN_ENABLE_TESTING=ON
SETUP   = . $(WS)/devel/setup.sh

.PHONY: all deps workspace build test demo bench scenarios sweep faults fuzz soak clean
all: build

deps:
	@bash scripts/install_deps.sh

# catkin caches the test environment when it first configures, and leaves out paths that do not exist
# yet: devel/lib/python3/dist-packages made beforehand keeps our python messages importable in rostests.
workspace:
	@mkdir -p $(WS)/src $(WS)/devel/lib/python3/dist-packages
	@ln -sfn $(CURDIR) $(WS)/src/pf_tracker

build: deps workspace
	cd $(WS) && catkin_make $(CATKIN_ARGS) -j$(JOBS)
	@grep -q 'devel/lib/python3/dist-packages' $(WS)/build/catkin_generated/setup_cached.sh || \
	  (echo "re-configuring: the cached test environment lacks the python path"; \
	   cd $(WS) && catkin_make --force-cmake $(CATKIN_ARGS) -j$(JOBS))

# Builds and runs every gtest, Python test and rostest, then counts the result files against the floor
# in test/expected_tests.txt (a dropped test binary or rostest fails the run).
# The sanitized fuzz harnesses (~3.5 min of clang on 2 cores) compile at nice 19 meanwhile: the rostests
# run in real time on about one core, and the fuzz smoke, run last, waits for that build and reuses it
# (scripts/fuzz.sh --build-only; its log is $(WS)/fuzz_build.log).
test: build
	rm -rf $(WS)/build/test_results
	cd $(WS) && catkin_make $(CATKIN_ARGS) -j$(JOBS) tests
	nice -n 19 bash scripts/fuzz.sh --build-only --work $(WS)/build/fuzz > $(WS)/fuzz_build.log 2>&1 &
	cd $(WS) && $(SETUP) && catkin_make $(CATKIN_ARGS) -j1 run_tests > $(WS)/run_tests.log 2>&1 || true
	@tail -n 40 $(WS)/run_tests.log
	@/usr/bin/python3 scripts/summarize_tests.py $(WS)/build/test_results --floor test/expected_tests.txt

demo: build
	@$(SETUP) && bash scripts/demo.sh

# The safety scenario suite, judged on ground truth: every scenario on the core-only simulation
# (seconds), then every one on the full stack in real time (~15 min): report/scenarios.{json,md,png}.
# SCENARIOS=name,name flies only those.
scenarios: build
	$(SETUP) && /usr/bin/python3 scripts/run_scenarios.py --report $(CURDIR)/report $(if $(SCENARIOS),--only $(SCENARIOS))

bench: build
	@$(SETUP) && bash scripts/bench.sh $(WS)/devel/lib/pf_tracker

# Experiments 1-4 on plants that are not the controller's model (scripts/sweep.py): report/sweep.{json,md,png}.
sweep: build
	@$(SETUP) && /usr/bin/python3 scripts/sweep.py --report $(CURDIR)/report

# The fault campaign on the full stack (doc/readme/faults.md): report/faults.json and faults.md.
faults: build
	@$(SETUP) && /usr/bin/python3 scripts/fault_campaign.py --report $(CURDIR)/report

# Long flight with random link and mocap faults (scripts/soak.py): RSS, CPU, latency drift; report/soak.*.
SOAK_MINUTES ?= 30
soak: build
	@$(SETUP) && /usr/bin/python3 scripts/soak.py --minutes $(SOAK_MINUTES) --report $(CURDIR)/report

# libFuzzer harnesses (test/fuzz/) with ASan/UBSan, FUZZ_BUDGET seconds each (findings in .ws/fuzz/findings/).
FUZZ_BUDGET ?= 60
fuzz: deps
	@bash scripts/fuzz.sh --budget $(FUZZ_BUDGET) --work $(WS)/fuzz

clean:
	rm -rf $(WS)
