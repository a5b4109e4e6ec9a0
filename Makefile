# zcbf_assist: `make demo` and `make test` set up everything they need in .venv.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: demo test test-fast test-stress test-launch lint reproduce bags clean

$(STAMP): requirements.txt setup.py package.xml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/zcbf-assist sim --scenario paper-4.3 --mode ros --out $(OUT)/demo

reproduce: $(STAMP)
	$(VENV)/bin/zcbf-assist reproduce --out $(OUT)/reproduce

BAG_SCENARIOS := paper-4.3 stationary-stop fast-approach appear-from-out-of-range \
	too-close-start joystick-reversing sensor-dropout

bags: $(STAMP)
	rm -rf bags/*/ $(OUT)/bags
	for s in $(BAG_SCENARIOS); do \
	  $(VENV)/bin/zcbf-assist sim --scenario $$s --mode offline --record \
	    --camera-profile 424x240@30 --depth-noise off --out $(OUT)/bags/$$s > /dev/null && \
	  mv $(OUT)/bags/$$s/bag bags/$$s || exit 1; \
	done
	$(VENV)/bin/zcbf-assist sim --scenario noisy-depth --mode offline --record \
	  --camera-profile 424x240@6 --out $(OUT)/bags/noisy-depth > /dev/null
	mv $(OUT)/bags/noisy-depth/bag bags/noisy-depth
	du -sh bags/*/

# Everything without DDS on TEST_WORKERS processes (pytest-xdist, a file per worker), then the
# DDS tier alone, one test at a time: its timing-bound tests see a machine no other test loads.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(PY) -m pytest -q --durations=15 -n $(TEST_WORKERS) --dist loadfile -m 'not ros'
	$(PY) -m pytest -q --durations=15 -m ros

test-fast: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m unit

# CI never flakes (issue 26): the DDS tier STRESS_RUNS times with STRESS_BUSY CPU-bound
# processes beside it; prints and writes (OUT/stress.json) how many runs passed.
STRESS_RUNS ?= 10
STRESS_BUSY ?= 2
STRESS_TIERS ?= ros
test-stress: $(STAMP)
	$(PY) test/stress.py --runs $(STRESS_RUNS) --busy $(STRESS_BUSY) --out $(OUT)/stress.json \
	  -- -m '$(STRESS_TIERS)'

# The launch file through the real `ros2 launch` machinery (issue 24): builds ros2cli, launch,
# launch_ros and launch_testing from tools/ros2_launch/src once (about 7 min, cached in
# $(LAUNCH_VENV)), colcon-builds the package into $(LAUNCH_WS), runs test_launch/*_launch.py.
LAUNCH_VENV ?= .venv-launch
LAUNCH_WS ?= .launch-ws
test-launch:
	tools/ros2_launch/setup.sh $(LAUNCH_VENV) $(LAUNCH_WS)
	tools/ros2_launch/run_tests.sh $(LAUNCH_VENV) $(LAUNCH_WS) test_launch/test_*_launch.py

lint: $(STAMP)
	$(VENV)/bin/ruff check .

clean:
	rm -rf $(VENV) $(OUT) build install log *.egg-info $(LAUNCH_VENV) $(LAUNCH_WS)
