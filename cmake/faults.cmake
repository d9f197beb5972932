# Faults component: the link fault proxy tool (core LinkFaultProxy in src/core/faults/, the library
# pf_tracker_faults). Its tests are gtests in test/unit/faults/ (model and proxy over real UDP).
add_executable(ardrone_link_proxy src/tools/ardrone_link_proxy.cpp)
target_link_libraries(ardrone_link_proxy pf_tracker_faults pf_tracker_warnings)
install(TARGETS ardrone_link_proxy RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# mocap_fault_injector: between the mocap driver's tf and the MocapNodelet (ROS node).
add_executable(mocap_fault_injector src/tools/mocap_fault_injector.cpp)
pf_ros_target(mocap_fault_injector)
target_link_libraries(mocap_fault_injector pf_tracker_faults)
install(TARGETS mocap_fault_injector RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- rostests: faults on purpose on the full stack, judged by ground truth (scripts/fault_check.py) ----
if(CATKIN_ENABLE_TESTING)
  pf_add_rostest(test/integration/fault_mocap_loss.test
    DEPENDENCIES mocap_fault_injector pf_tracker_controller_nodelets)
  pf_add_rostest(test/integration/fault_process_manager.test  # kill -9 of a drone's manager (process faults)
    DEPENDENCIES pf_tracker_controller_nodelets)
endif()

# ---- fuzz smoke: every libFuzzer harness (test/fuzz/, clang + ASan/UBSan) for 10 s; `make fuzz` runs 60 s each ----
if(CATKIN_ENABLE_TESTING)
  catkin_run_tests_target("fuzz" smoke "fuzz-smoke.xml"
    COMMAND "bash ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh --budget 6 --seed 1 --work ${CMAKE_BINARY_DIR}/fuzz --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/fuzz-smoke.xml")
endif()

# ---- short soak (1 minute of flight through random link and mocap faults); `make soak` runs 30 ----
if(CATKIN_ENABLE_TESTING)
  catkin_run_tests_target("soak" short "soak-short.xml"
    COMMAND "${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/soak.py --minutes 1 --period 3 --report ${CMAKE_BINARY_DIR}/soak_report --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/soak-short.xml"
    DEPENDENCIES ardrone_link_proxy mocap_fault_injector pf_tracker_controller_nodelets)
endif()
