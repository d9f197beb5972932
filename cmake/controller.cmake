# Controller component: ControllerNodelet (lib/libpf_tracker_controller_nodelets), the latency
# benchmark, the fleet/metrics scripts and the rostests (experiments 1-4, two drones, launch checks).
# The logic (field, mapping, mission modes, geofence, ControllerCore) is the core library
# pf_tracker_control (src/core/control/).
add_library(pf_tracker_controller_nodelets src/nodelets/controller_nodelet.cpp)
pf_ros_target(pf_tracker_controller_nodelets)

install(TARGETS pf_tracker_controller_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(PROGRAMS scripts/fleet_manager.py scripts/fleet_launch.py scripts/demo.sh
  scripts/metrics_node.py scripts/run_experiments.py scripts/fault_check.py scripts/junit_unittest.py
  scripts/scenario_check.py scripts/run_scenarios.py scripts/qp_oracle.py
  scripts/remote_stack.py scripts/remote_machine_check.py scripts/loopback_sshd.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# Latency benchmark (make bench): mocap stamp -> AT*PCMD datagram leaving the driver, in the full stack.
add_executable(bench_latency src/tools/bench_latency.cpp)
pf_ros_target(bench_latency)
set_target_properties(bench_latency PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- rostests: the paper's experiments on the full stack, the two-drone smoke test, launch checks ----
if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  foreach(t experiment_1_static experiment_2_obstacle experiment_3_person experiment_4_rectangle two_drones
            experiment_1_drag_minus30 experiment_3_drag_minus30  # sweep corners (make sweep)
            identification  # a mismatched airframe converges, a bad estimate is rejected (issue 12)
            weak_airframe  # experiment 3 on a weak airframe at the recommended tilt limit (issue 12)
            fleet_transaction
            remote_machines  # two drones' stacks on a second machine through ssh (scripts/remote_stack.py)
            safety_head_on safety_person_crossing safety_u_shape  # safety scenarios (make scenarios)
            safety_swap_4 safety_body_side_2mps)  # generated from the suite: scripts/full_stack_scenario.py --package
    pf_add_rostest(test/integration/${t}.test DEPENDENCIES pf_tracker_controller_nodelets)
  endforeach()
  # every launch file of this component parses and resolves its includes and arguments
  roslaunch_add_file_check(launch/full_stack.launch USE_TEST_DEPENDENCIES)
  roslaunch_add_file_check(launch/drone.launch USE_TEST_DEPENDENCIES)
  roslaunch_add_file_check(launch/sim_world.launch USE_TEST_DEPENDENCIES)
endif()

# The safety filter's cost per control step next to the field's (make bench).
add_executable(bench_safety src/tools/bench_safety.cpp)
target_link_libraries(bench_safety pf_tracker_core pf_tracker_warnings)
set_target_properties(bench_safety PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
