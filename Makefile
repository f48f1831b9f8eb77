# planetary_perception: `make demo` runs the suite on its embedded data, `make test` runs every test.
# Both install what is missing (Debian packages) and build first.
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
# Debian's ROS python modules live under /usr: its python3 must come before any pyenv on PATH.
export PATH := /usr/bin:/bin:/usr/sbin:/sbin:$(PATH)
export PYTHONNOUSERSITE := 1
unexport PYTHONPATH PYTHONHOME
# Tests and the demo talk to a master on this machine; a host name that does not resolve (as in a
# container or chroot) must not break them. An ROS_HOSTNAME or ROS_IP already set is kept.
ifeq ($(origin ROS_IP),undefined)
export ROS_HOSTNAME ?= localhost
endif

ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
WS := $(ROOT)/.ws
PKG := planetary_perception
JOBS ?= $(shell nproc)
BUILD_TYPE ?= Release
RESULTS := $(WS)/build/$(PKG)/test_results
SETUP := source $(WS)/devel/setup.bash

.PHONY: all deps build test demo bench lint format clean
all: build

deps:
	@bash $(ROOT)/scripts/install_deps.sh $(ROOT)/debian-packages.txt

$(WS)/.catkin_tools:
	mkdir -p $(WS)/src
	ln -sfn $(ROOT) $(WS)/src/$(PKG)
	cd $(WS) && catkin init >/dev/null && \
	  catkin config --extend-none >/dev/null 2>&1 || true
	cd $(WS) && catkin config --cmake-args -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) >/dev/null

build: deps $(WS)/.catkin_tools
	cd $(WS) && catkin build $(PKG) --no-status --summarize -j$(JOBS) --make-args all tests

test: build
	rm -rf $(RESULTS)
	cd $(WS) && $(SETUP) && catkin build $(PKG) --no-deps --no-status --make-args run_tests -j1 >$(WS)/run_tests.log 2>&1 \
	  || { tail -n 60 $(WS)/run_tests.log; }
	/usr/bin/python3 $(ROOT)/scripts/test_summary.py $(RESULTS) --log $(WS)/run_tests.log \
	  --expected $$($(MAKE) -s -C $(WS)/build/$(PKG) help | grep -cE '_run_tests_$(PKG)_(gtest|rostest)_')

# The depot (and its map), the skyline DEM with its queries and the SLAM sequence; make_demo_data.sh makes what is missing.
DEMO_DATA := $(ROOT)/data/demo_depot_map/depot_map.yaml $(ROOT)/data/demo_skyline/queries/queries.yaml \
  $(ROOT)/data/demo_sequence/sequence.bag
$(DEMO_DATA) &:
	bash $(ROOT)/scripts/make_demo_data.sh $(WS)/devel/lib/$(PKG) $(ROOT)/data

# roslaunch exits 0 whatever its nodes did: demo_report's last line says whether the demo worked.
demo: build
	@$(MAKE) --no-print-directory $(DEMO_DATA)
	$(SETUP) && roslaunch $(PKG) demo.launch headless:=true output_dir:=$(WS)/demo_output 2>&1 | tee $(WS)/demo.log
	@grep -q '^demo: OK' $(WS)/demo.log || { echo "make demo: the demo did not complete (see above)"; exit 1; }

# The demo under Xvfb with rviz: the suite's view and each node's, as docs/rviz_<view>.png (README, Screenshots).
.PHONY: screenshots
screenshots: build
	@$(MAKE) --no-print-directory $(DEMO_DATA)
	bash $(ROOT)/scripts/screenshots.sh $(ROOT)/docs

# BENCH_GRID=quick renders 80 capture-grid pairs instead of all 1,040; SKYLINE_QUERIES sets the
# number of skyline queries rendered on the real SRTM DEM (about 3 s each).
BENCH_GRID ?= full
SKYLINE_QUERIES ?= 100
SHARED_DATA ?= $(abspath $(ROOT)/../shared/data)
SRTM := $(SHARED_DATA)/srtm_indian_peaks_small/SRTMGL3_40.09_-105.55_40.21_-105.35.asc
FLAT := $(SHARED_DATA)/hydrosheds_fort_worth/dem.tif
MARSSCAPES := $(SHARED_DATA)/marsscapes_137_1
# The closed-loop trials with the servo node's registration settings (README, Toolpoint servoing).
TRIALS := $(WS)/devel/lib/$(PKG)/toolpoint_servo_trials --jobs $(JOBS)
CHANGED_LIGHT := --light changed --config $(ROOT)/config/toolpoint_servo_changed_light.yaml
SKYLINE_EVAL := $(WS)/devel/lib/$(PKG)/skyline_localization_eval --view-horizon-m 20000 --quiet
bench: build
	$(WS)/devel/lib/$(PKG)/segmentation_bench --models $(ROOT)/models
	$(WS)/devel/lib/$(PKG)/tube_localization_bench
	$(WS)/devel/lib/$(PKG)/world_bench --grid $(BENCH_GRID)
	$(WS)/devel/lib/$(PKG)/skyline_localization_bench --data $(SHARED_DATA)
	$(WS)/devel/lib/$(PKG)/toolpoint_registration_bench
	$(WS)/devel/lib/$(PKG)/toolpoint_registration_eval --synthetic 10 --out $(WS)/bench/toolpoint_registration_synthetic
	@if [ -d $(SHARED_DATA)/vis_nir_registration ] && [ -d $(SHARED_DATA)/srif_multimodal ]; then \
	  echo "toolpoint registration: real VIS-NIR and SRIF multimodal pairs"; \
	  $(WS)/devel/lib/$(PKG)/toolpoint_registration_eval --vis-nir $(SHARED_DATA)/vis_nir_registration \
	    --srif $(SHARED_DATA)/srif_multimodal --out $(WS)/bench/toolpoint_registration_real; \
	  echo "toolpoint registration: the same pairs, SeqSLAM on MIND descriptors"; \
	  $(WS)/devel/lib/$(PKG)/toolpoint_registration_eval --vis-nir $(SHARED_DATA)/vis_nir_registration \
	    --srif $(SHARED_DATA)/srif_multimodal --methods seqslam --representation mind \
	    --out $(WS)/bench/toolpoint_registration_real_mind; \
	else echo "toolpoint registration on real pairs skipped: no VIS-NIR / SRIF in $(SHARED_DATA)"; fi
	$(TRIALS) --light ideal --out $(WS)/bench/toolpoint_servo_ideal
	$(TRIALS) $(CHANGED_LIGHT) --out $(WS)/bench/toolpoint_servo_changed
	$(TRIALS) $(CHANGED_LIGHT) --modality albedo --out $(WS)/bench/toolpoint_servo_changed_albedo
	@if [ -f $(SRTM) ] && [ -f $(FLAT) ]; then \
	  echo "skyline: SRTM Indian Peaks, $(SKYLINE_QUERIES) rendered queries, exact sky masks"; \
	  $(SKYLINE_EVAL) --dem $(SRTM) --render $(SKYLINE_QUERIES) --seed 2 --out $(WS)/bench/skyline_srtm; \
	  echo "skyline: the same queries, baseline: the earlier refinement (a panorama rendered at every position)"; \
	  $(SKYLINE_EVAL) --dem $(SRTM) --queries $(WS)/bench/skyline_srtm/queries --refine-method grid --refine-levels 3 \
	    --refine-candidates 3 --refine-half 3 --out $(WS)/bench/skyline_srtm_grid; \
	  echo "skyline: the same, 90-degree camera"; \
	  $(SKYLINE_EVAL) --dem $(SRTM) --render $(SKYLINE_QUERIES) --seed 2 --hfov-deg 90 --out $(WS)/bench/skyline_srtm_wide; \
	  echo "skyline: SRTM, 30 of the queries, sky masks from the segmentation model"; \
	  $(SKYLINE_EVAL) --dem $(SRTM) --render 30 --seed 1 --mask model --model $(ROOT)/models/sky_terrain.onnx \
	    --snap-px 20 --out $(WS)/bench/skyline_srtm_model; \
	  echo "skyline: flat HydroSHEDS Fort Worth, 20 rendered queries (all should be rejected)"; \
	  $(SKYLINE_EVAL) --dem $(FLAT) --render 20 --seed 3 --out $(WS)/bench/skyline_flat; \
	else echo "skyline evaluation skipped: no SRTM / HydroSHEDS DEM in $(SHARED_DATA)"; fi
	@if [ -f $(MARSSCAPES)/137_1.png ]; then \
	  echo "skyline: MarsScapes 137_1 crops (real), headings against its labelled horizon, model masks"; \
	  /usr/bin/python3 $(ROOT)/scripts/make_panorama_queries.py --image $(MARSSCAPES)/137_1.png \
	    --labels $(MARSSCAPES)/137_1_color.png --out $(WS)/bench/marsscapes_queries; \
	  $(SKYLINE_EVAL) --reference-horizon $(WS)/bench/marsscapes_queries/horizon.csv \
	    --queries $(WS)/bench/marsscapes_queries --mask model --model $(ROOT)/models/sky_terrain.onnx --snap-px 20 \
	    --out $(WS)/bench/skyline_marsscapes; \
	else echo "MarsScapes heading check skipped: no $(MARSSCAPES)"; fi
	@$(MAKE) --no-print-directory bench-tube
	@$(MAKE) --no-print-directory bench-slam
	@$(MAKE) --no-print-directory bench-dense

# Tube localization: the README's slices of the world's capture grid (rendered once into
# .ws/bench/tube_grid_*), with the guided passes (default) and the paper's method alone.
.PHONY: bench-tube
bench-tube: build
	bash $(ROOT)/scripts/bench_tube_slices.sh --bin $(WS)/devel/lib/$(PKG) --out $(WS)/bench --jobs $(JOBS)

# The all-pairs benchmark on the full capture grid (1,040 captures, 539,760 pairs): about 2 hours on
# 2 cores, so not part of `make bench`. ARGS passes --shard k/N, --merge-only, --out.
.PHONY: bench-tube-all
bench-tube-all: build
	bash $(ROOT)/scripts/bench_tube_all_pairs.sh --bin $(WS)/devel/lib/$(PKG) --jobs $(JOBS) $(ARGS)

# Stereo SLAM: time per frame at three sizes, the real EuRoC clip, the world's whole loop traverse
# (985 pairs rendered once into .ws/bench/slam_loop, about 2 minutes) with loop closure, and two replays of
# its bag that must give identical trajectories.
EUROC := $(SHARED_DATA)/euroc_v1_01_micro
SLAM_EVAL := $(WS)/devel/lib/$(PKG)/stereo_slam_eval --config $(ROOT)/config/stereo_slam.yaml --quiet
SLAM_LOOP := $(WS)/bench/slam_loop
VOCABULARY = $(ROOT)/models/stereo_slam_vocabulary_$(1).yml.gz
.PHONY: bench-slam
bench-slam: build
	$(WS)/devel/lib/$(PKG)/stereo_slam_bench $(if $(wildcard $(EUROC)/mav0),--euroc $(EUROC))
	@if [ -d $(EUROC)/mav0 ]; then for f in akaze orb; do \
	  echo "stereo SLAM on the real EuRoC V1_01 micro clip, $$f"; \
	  $(SLAM_EVAL) --data $(EUROC) --features $$f --vocabulary $(call VOCABULARY,$$f) --out $(WS)/bench/slam_euroc_$$f; \
	done; else echo "stereo SLAM on EuRoC skipped: no $(EUROC)"; fi
	@[ -f $(SLAM_LOOP)/sequence.bag ] || $(WS)/devel/lib/$(PKG)/world_sequence --out $(SLAM_LOOP) \
	  --bag $(SLAM_LOOP)/sequence.bag --quiet
	@for f in akaze orb; do echo "stereo SLAM on the world's loop traverse, $$f, loop closure on"; \
	  $(SLAM_EVAL) --data $(SLAM_LOOP) --features $$f --vocabulary $(call VOCABULARY,$$f) --out $(WS)/bench/slam_loop_$$f; \
	done
	@echo "stereo SLAM on the world's loop traverse, akaze, loop closure off"
	$(SLAM_EVAL) --data $(SLAM_LOOP) --features akaze --out $(WS)/bench/slam_loop_open
	@if [ -d $(SHARED_DATA)/middlebury2014_motorcycle_q ]; then \
	  echo "dense disparity on the real Middlebury 2014 motorcycle (quarter resolution)"; \
	  $(WS)/devel/lib/$(PKG)/disparity_eval --data $(SHARED_DATA)/middlebury2014_motorcycle_q; \
	else echo "disparity evaluation skipped: no middlebury2014_motorcycle_q in $(SHARED_DATA)"; fi
	@for run in 1 2; do $(SLAM_EVAL) --bag $(SLAM_LOOP)/sequence.bag --features orb --frames 300 \
	  --vocabulary $(call VOCABULARY,orb) --out $(WS)/bench/slam_replay_$$run > /dev/null; done
	@cmp -s $(WS)/bench/slam_replay_1/estimate_tum.txt $(WS)/bench/slam_replay_2/estimate_tum.txt \
	  && echo "stereo SLAM: two replays of the loop bag (300 pairs) gave identical trajectories" \
	  || { echo "stereo SLAM: two replays of the same bag DIFFER"; exit 1; }

# Dense mapping: disparity, cloud and insertion throughput and memory (one core), then the dense map
# of the world's loop traverse (bench-slam's) with the SLAM's poses against its ground-truth terrain.
DENSE_EVAL := $(WS)/devel/lib/$(PKG)/dense_map_eval --config $(ROOT)/config/stereo_slam.yaml --quiet
.PHONY: bench-dense
bench-dense: build
	$(WS)/devel/lib/$(PKG)/dense_mapping_bench
	@[ -f $(SLAM_LOOP)/sequence.bag ] || $(WS)/devel/lib/$(PKG)/world_sequence --out $(SLAM_LOOP) \
	  --bag $(SLAM_LOOP)/sequence.bag --quiet
	@[ -f $(SLAM_LOOP)_truth/terrain.pcd ] || $(WS)/devel/lib/$(PKG)/world_export --out $(SLAM_LOOP)_truth \
	  --preset site --seed 1 --cell 0.02
	@for f in orb akaze; do echo "dense map of the world's loop traverse, $$f, SLAM poses, against the terrain"; \
	  $(DENSE_EVAL) --data $(SLAM_LOOP) --reference $(SLAM_LOOP)_truth/terrain.pcd --features $$f \
	    --vocabulary $(call VOCABULARY,$$f) --out $(WS)/bench/dense_loop_$$f; \
	done

# A long replay: data/demo_sequence looped at half speed into the SLAM (dense map on) and the
# segmentation for SOAK_MINUTES, each node's memory sampled every minute (README, Long replay).
SOAK_MINUTES ?= 30
.PHONY: soak
soak: build
	@$(MAKE) --no-print-directory $(DEMO_DATA)
	bash $(ROOT)/scripts/soak_replay.sh --minutes $(SOAK_MINUTES) --rate 0.5 --out $(WS)/bench/soak_replay

# The unit gtests (catkin_add_gtest, test/unit/) and the libraries and tools they need, built with
# AddressSanitizer (LeakSanitizer on) and UndefinedBehaviorSanitizer in their own workspace (.ws is
# untouched), then each run as run_tests runs it: any failure or sanitizer report fails. The tools
# the build runs to render test data run sanitized too. Third-party suppressions: test/sanitize/.
SAN_WS := $(ROOT)/.ws_sanitize
SAN_FLAGS := -fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer -fno-sanitize-recover=all
SAN_JOBS ?= 2
# A prefix for the build command on a shared machine, e.g. SAN_BUILD_WRAP="flock /tmp/build.lock".
SAN_BUILD_WRAP ?=
# Braces: make counts the delimiter of the call, and the sed script holds an unmatched '('.
SAN_GTESTS := ${shell sed -n 's/^ *catkin_add_gtest(\([A-Za-z0-9_]*\).*/\1/p' $(ROOT)/CMakeLists.txt}
SAN_ENV := ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:suppressions=$(ROOT)/test/sanitize/ubsan.supp \
  LSAN_OPTIONS=suppressions=$(ROOT)/test/sanitize/lsan.supp:print_suppressions=0
.PHONY: sanitize
$(SAN_WS)/.catkin_tools:
	mkdir -p $(SAN_WS)/src
	ln -sfn $(ROOT) $(SAN_WS)/src/$(PKG)
	cd $(SAN_WS) && catkin init >/dev/null && \
	  catkin config --extend-none >/dev/null 2>&1 || true
	cd $(SAN_WS) && catkin config --cmake-args -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS=$(SAN_FLAGS)" \
	  "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined" "-DCMAKE_SHARED_LINKER_FLAGS=-fsanitize=address,undefined" >/dev/null
	cd $(SAN_WS) && catkin build $(PKG) --no-status -j$(SAN_JOBS) --make-args cmake_check_build_system >/dev/null

sanitize: deps $(SAN_WS)/.catkin_tools
	cd $(SAN_WS) && $(SAN_ENV) $(SAN_BUILD_WRAP) nice -n 10 catkin build $(PKG) --no-deps --no-status --summarize -j$(SAN_JOBS) \
	  --make-args $(SAN_GTESTS)
	nice -n 10 bash $(ROOT)/scripts/run_sanitized_gtests.sh $(SAN_WS) $(PKG) $(ROOT) $(SAN_GTESTS)

lint: $(WS)/.catkin_tools
	catkin_lint --strict -W2 $(WS)/src/$(PKG)
	cd $(ROOT) && find include src nodes test tools bench \( -name '*.h' -o -name '*.cpp' \) -print0 | xargs -0 clang-format --dry-run --Werror

format:
	cd $(ROOT) && find include src nodes test tools bench \( -name '*.h' -o -name '*.cpp' \) -print0 | xargs -0 clang-format -i

clean:
	rm -rf $(WS)
