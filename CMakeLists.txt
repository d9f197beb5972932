cmake_minimum_required(VERSION 3.16)
project(pf_tracker)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# -Werror applies to our own targets only (pf_tracker_warnings), never to generated or system code.
add_library(pf_tracker_warnings INTERFACE)
target_compile_options(pf_tracker_warnings INTERFACE -Wall -Wextra -Werror)

set(PF_CATKIN_COMPONENTS
  roscpp nodelet pluginlib std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs visualization_msgs
  diagnostic_msgs diagnostic_updater dynamic_reconfigure tf2 tf2_ros tf2_geometry_msgs
  interactive_markers rviz)
find_package(catkin REQUIRED COMPONENTS ${PF_CATKIN_COMPONENTS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(octomap REQUIRED)
find_package(fcl REQUIRED)
find_package(yaml-cpp REQUIRED)

# ---- messages, services, dynamic_reconfigure (every file in msg/, srv/, cfg/) ----
file(GLOB PF_MSG_PATHS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/msg/*.msg)
file(GLOB PF_SRV_PATHS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/srv/*.srv)
file(GLOB PF_CFG_PATHS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cfg/*.cfg)
set(PF_MSG_FILES "")
foreach(f ${PF_MSG_PATHS})
  get_filename_component(n ${f} NAME)
  list(APPEND PF_MSG_FILES ${n})
endforeach()
set(PF_SRV_FILES "")
foreach(f ${PF_SRV_PATHS})
  get_filename_component(n ${f} NAME)
  list(APPEND PF_SRV_FILES ${n})
endforeach()
add_message_files(FILES ${PF_MSG_FILES})
add_service_files(FILES ${PF_SRV_FILES})
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs)
if(PF_CFG_PATHS)
  set(PF_CFG_RELATIVE "")
  foreach(f ${PF_CFG_PATHS})
    file(RELATIVE_PATH r ${PROJECT_SOURCE_DIR} ${f})
    list(APPEND PF_CFG_RELATIVE ${r})
  endforeach()
  generate_dynamic_reconfigure_options(${PF_CFG_RELATIVE})
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES pf_tracker_util pf_tracker_safety pf_tracker_control pf_tracker_ardrone pf_tracker_mocap
            pf_tracker_map pf_tracker_viz pf_tracker_ident pf_tracker_faults pf_tracker_fleet pf_tracker_sim
  CATKIN_DEPENDS message_runtime ${PF_CATKIN_COMPONENTS}
  DEPENDS EIGEN3)

# ---- the core: pure C++17 + Eigen + FCL + OctoMap, no ROS; one library per component folder ----
# src/core/<component>/ and include/pf_tracker/core/<component>/ hold the same boxes; the links below
# are the allowed dependencies. The product (control, ardrone, mocap, map) never links sim.
function(pf_core_component name)
  cmake_parse_arguments(ARG "" "" "DEPENDS;LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/${name}/*.cpp)
  add_library(pf_tracker_${name} ${sources})
  target_include_directories(pf_tracker_${name} PUBLIC
    ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR} ${OCTOMAP_INCLUDE_DIRS})
  set(deps "")
  foreach(d ${ARG_DEPENDS})
    list(APPEND deps pf_tracker_${d})
  endforeach()
  target_link_libraries(pf_tracker_${name} PUBLIC ${deps} ${ARG_LIBS} PRIVATE pf_tracker_warnings)
  set_target_properties(pf_tracker_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
pf_core_component(util)
pf_core_component(safety  DEPENDS util)
pf_core_component(ident   DEPENDS util)
# gcc 12 warns falsely ("maybe-uninitialized") inside Eigen 3.4's SelfAdjointEigenSolver at -O2.
set_source_files_properties(src/core/ident/plant_identifier.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
pf_core_component(control DEPENDS util safety ident)
pf_core_component(ardrone DEPENDS util)
pf_core_component(mocap   DEPENDS util control)
pf_core_component(map     DEPENDS util LIBS ${OCTOMAP_LIBRARIES} fcl yaml-cpp)
pf_core_component(viz     DEPENDS util control)
pf_core_component(faults  DEPENDS util ardrone LIBS yaml-cpp)
pf_core_component(fleet   DEPENDS util control)
pf_core_component(sim     DEPENDS util control ardrone mocap map fleet LIBS yaml-cpp)
set(PF_CORE_COMPONENTS util safety control ardrone mocap map viz ident faults fleet sim)
# pf_tracker_core: every component at once, for the ROS-side targets and the tests.
add_library(pf_tracker_core INTERFACE)
foreach(c ${PF_CORE_COMPONENTS})
  target_link_libraries(pf_tracker_core INTERFACE pf_tracker_${c})
endforeach()

# Includes for ROS-side targets (nodelets, tools, rviz plugin).
set(PF_ROS_INCLUDES ${PROJECT_SOURCE_DIR}/include ${catkin_INCLUDE_DIRS})
set(PF_ROS_DEPS ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})

# A ROS-side target of ours (nodelet library, node, tool): our and catkin's includes, the core,
# roscpp & co., our warnings, and generated messages built before it.
function(pf_ros_target target)
  target_include_directories(${target} PRIVATE ${PF_ROS_INCLUDES})
  target_link_libraries(${target} pf_tracker_core ${catkin_LIBRARIES} pf_tracker_warnings)
  add_dependencies(${target} ${PF_ROS_DEPS})
endfunction()

# ---- rostests on a loopback block of their own ----
# pf_add_rostest() registers a rostest like add_rostest(), but runs it through scripts/rostest_isolated.py,
# which takes a free loopback block (127.77.K.0/24) under a lock file and exports it as PF_LOOPBACK_NET:
# the emulator and fleet_launch.py put the simulated drones there, so two `make test` runs on one machine
# never share an address. rostest itself already starts its master on a free port.
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  function(pf_add_rostest file)
    cmake_parse_arguments(ARG "" "" "DEPENDENCIES" ${ARGN})
    set(path ${PROJECT_SOURCE_DIR}/${file})
    if(NOT EXISTS ${path})
      message(FATAL_ERROR "pf_add_rostest: no rostest file ${file}")
    endif()
    string(REPLACE "/" "_" testname ${file})
    get_filename_component(output ${testname} NAME_WE)
    set(cmd "${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/rostest_isolated.py --pkgdir=${PROJECT_SOURCE_DIR} --package=${PROJECT_NAME} --results-filename ${output}.xml --results-base-dir \"${CATKIN_TEST_RESULTS_DIR}\" ${path}")
    catkin_run_tests_target("rostest" ${testname} "rostest-${output}.xml" COMMAND ${cmd}
      DEPENDENCIES ${ARG_DEPENDENCIES})
  endfunction()
  # A gtest executable (built by `make tests`) and the rostest that runs it.
  function(pf_add_rostest_gtest target file)
    add_executable(${target} EXCLUDE_FROM_ALL ${ARGN})
    target_include_directories(${target} PRIVATE ${GTEST_INCLUDE_DIRS})
    target_link_libraries(${target} ${GTEST_LIBRARIES})
    if(TARGET tests)
      add_dependencies(tests ${target})
    endif()
    pf_add_rostest(${file} DEPENDENCIES ${target})
  endfunction()
endif()

# ---- core unit tests: every test/unit/<component>/test_*.cpp is one gtest linked to the core ----
if(CATKIN_ENABLE_TESTING)
  foreach(c ${PF_CORE_COMPONENTS})
    file(GLOB PF_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/${c}/test_*.cpp)
    foreach(t ${PF_UNIT_TESTS})
      get_filename_component(name ${t} NAME_WE)
      catkin_add_gtest(${name} ${t} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      target_link_libraries(${name} pf_tracker_core pf_tracker_warnings gtest_main)
      target_compile_definitions(${name} PRIVATE PF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endforeach()
    # plain Python tests (no ROS master) next to the gtests: test/unit/<component>/test_*.py
    file(GLOB PF_PY_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/${c}/test_*.py)
    foreach(t ${PF_PY_TESTS})
      get_filename_component(name ${t} NAME_WE)
      catkin_run_tests_target("python" ${name} "python-${name}.xml"
        COMMAND "${PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/junit_unittest.py ${t} ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/python-${name}.xml")
    endforeach()
  endforeach()
endif()

# ---- components: each file builds one part of the system and registers its own tests ----
foreach(component ardrone mocap map controller fleet viz rviz faults tools)
  include(${PROJECT_SOURCE_DIR}/cmake/${component}.cmake OPTIONAL)
endforeach()

# ---- install ----
install(TARGETS pf_tracker_util pf_tracker_safety pf_tracker_control pf_tracker_ardrone pf_tracker_mocap
  pf_tracker_map pf_tracker_viz pf_tracker_ident pf_tracker_faults pf_tracker_fleet pf_tracker_sim
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/pf_tracker/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml rviz_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config rviz maps DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
