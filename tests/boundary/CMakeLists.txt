# Every library that core consists of, with everything it links, written at generate
# time so the check sees the real dependency graph rather than a list kept by hand.
get_property(core_components TARGET cocarry_core PROPERTY INTERFACE_LINK_LIBRARIES)
set(link_lines "")
foreach(component IN LISTS core_components)
  if(NOT component MATCHES "^cocarry_core_[a-z_]+$")
    continue()  # directory markers CMake adds when a subdirectory links
  endif()
  string(APPEND link_lines "${component}: $<TARGET_PROPERTY:${component},INTERFACE_LINK_LIBRARIES>\n")
  get_target_property(type ${component} TYPE)
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    string(APPEND link_lines "${component}: $<TARGET_PROPERTY:${component},LINK_LIBRARIES>\n")
  endif()
endforeach()
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/core_links.txt CONTENT "${link_lines}")
add_test(NAME core_information_boundary
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${COCARRY_SOURCE_DIR} -DLINK_FILE=${CMAKE_CURRENT_BINARY_DIR}/core_links.txt
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_core_boundary.cmake)
set_tests_properties(core_information_boundary PROPERTIES ${COCARRY_TEST_CORE} LABELS unit)

# No process-wide mutable state in core or sim, no function in core over 120 lines, and
# sim::run_trial under 80 (a text scan: tests/boundary/check_house_rules.py).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME house_rules COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_house_rules.py ${COCARRY_SOURCE_DIR})
set_tests_properties(house_rules PROPERTIES ${COCARRY_TEST_CORE} LABELS unit)
