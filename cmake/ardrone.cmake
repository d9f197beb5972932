# AR.Drone 2.0 component: codec fuzz test (sanitized), driver nodelet, emulator, benchmark, rostests.
# The codec, link, UDP and FTP are the core library pf_tracker_ardrone (src/core/ardrone/); the emulated
# drone is in pf_tracker_sim (src/core/sim/ardrone_emulator_core.cpp).

# ---- fuzz-style mutation test, built with AddressSanitizer + UndefinedBehaviorSanitizer ----
# It compiles the codec sources itself so that the code under test is instrumented too.
if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(fuzz_navdata_mutations
    test/unit/ardrone/fuzz_navdata_mutations.cpp
    src/core/ardrone/navdata.cpp src/core/ardrone/at_command.cpp src/core/util/validation.cpp
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(TARGET fuzz_navdata_mutations)
    target_include_directories(fuzz_navdata_mutations PRIVATE ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
    target_compile_definitions(fuzz_navdata_mutations PRIVATE PF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(fuzz_navdata_mutations PRIVATE
      -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    target_link_options(fuzz_navdata_mutations PRIVATE -fsanitize=address,undefined)
    target_link_libraries(fuzz_navdata_mutations pf_tracker_warnings gtest_main)
  endif()
endif()

# ---- driver nodelet (pf_tracker::ArdroneDriverNodelet, nodelet_plugins.xml) ----
add_library(pf_tracker_ardrone_nodelets src/nodelets/ardrone_driver_nodelet.cpp)
pf_ros_target(pf_tracker_ardrone_nodelets)
install(TARGETS pf_tracker_ardrone_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# ---- emulator: several protocol-faithful drones in one process ----
add_executable(ardrone_emulator src/tools/ardrone_emulator.cpp)
pf_ros_target(ardrone_emulator)
install(TARGETS ardrone_emulator RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- integration rostests: driver + emulator over real UDP on loopback 127.0.0.2-5 ----
if(CATKIN_ENABLE_TESTING)
  pf_add_rostest_gtest(ardrone_integration_test test/integration/ardrone_flight.test
    test/integration/ardrone_integration_test.cpp)
  if(TARGET ardrone_integration_test)
    target_include_directories(ardrone_integration_test PRIVATE ${PF_ROS_INCLUDES})
    target_link_libraries(ardrone_integration_test ${catkin_LIBRARIES} pf_tracker_warnings)
    add_dependencies(ardrone_integration_test ${PF_ROS_DEPS} ardrone_emulator pf_tracker_ardrone_nodelets)
    pf_add_rostest(test/integration/ardrone_fleet.test DEPENDENCIES ardrone_integration_test)
    pf_add_rostest(test/integration/ardrone_watchdog.test DEPENDENCIES ardrone_integration_test)
  endif()
  # Every firmware profile of the emulator flown by the driver (issue 16).
  pf_add_rostest_gtest(ardrone_profiles_test test/integration/ardrone_profiles.test
    test/integration/ardrone_profiles_test.cpp)
  if(TARGET ardrone_profiles_test)
    target_include_directories(ardrone_profiles_test PRIVATE ${PF_ROS_INCLUDES})
    target_link_libraries(ardrone_profiles_test ${catkin_LIBRARIES} pf_tracker_warnings)
    add_dependencies(ardrone_profiles_test ${PF_ROS_DEPS} ardrone_emulator pf_tracker_ardrone_nodelets)
  endif()
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/ardrone_driver.launch)
  roslaunch_add_file_check(launch/ardrone_emulator.launch)
endif()

# ---- benchmark (make bench) ----
add_executable(bench_ardrone_codec src/tools/bench_ardrone_codec.cpp)
target_link_libraries(bench_ardrone_codec pf_tracker_core pf_tracker_warnings)
target_compile_definitions(bench_ardrone_codec PRIVATE PF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ---- ardrone/navdata is wire-compatible with ardrone_autonomy/Navdata (same MD5) ----
if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_navdata_msg_md5 test/ros/test_navdata_msg_md5.cpp WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  if(TARGET test_navdata_msg_md5)
    target_include_directories(test_navdata_msg_md5 PRIVATE ${PF_ROS_INCLUDES})
    target_link_libraries(test_navdata_msg_md5 ${catkin_LIBRARIES} pf_tracker_warnings gtest_main)
    add_dependencies(test_navdata_msg_md5 ${PF_ROS_DEPS})
    target_compile_definitions(test_navdata_msg_md5 PRIVATE PF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()
