find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# Every test takes one of the resource "cores" (deploy/test.sh gives ctest one per core and
# a job more), except those that mostly wait on the wall clock (WAITS: a real-time carry
# through a serial-line emulator), which then run beside the others instead of holding a
# core idle. A plain `ctest` without a resource spec ignores this.
set(COCARRY_TEST_CORE RESOURCE_GROUPS "cores:1")

# cocarry_test(NAME SOURCES... [LIBS libs...] [LABELS labels...] [WAITS])
# One GoogleTest executable; each TEST becomes its own CTest case.
function(cocarry_test name)
  cmake_parse_arguments(ARG "WAITS" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE COCARRY_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    COCARRY_SOURCE_DIR="${COCARRY_SOURCE_DIR}")
  set(core ${COCARRY_TEST_CORE})
  if(ARG_WAITS)
    set(core "")
  endif()
  # The discovered tests' properties are set by a script ctest reads after the discovery's
  # (gtest_discover_tests' PROPERTIES would split a list of labels into keys and values).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake")
  file(WRITE "${script}" "if(${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${ARG_LABELS}\" ${core})\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

# cocarry_bench(NAME SOURCES... [LIBS libs...]): a build/bin/bench_* program, built
# with the tests but never timed as a test.
function(cocarry_bench name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE COCARRY_SOURCE_DIR="${COCARRY_SOURCE_DIR}")
endfunction()

add_subdirectory(core)
add_subdirectory(hw)
add_subdirectory(sim)
add_subdirectory(server)
add_subdirectory(integration)
add_subdirectory(boundary)
add_subdirectory(browser)
add_subdirectory(fuzz)
