# Structure of the source tree: the #include "core/..." graph of core/ has no cycle between files
# or between concern folders (check_include_cycles.py); the checker's own self-test runs first.
find_program(SBMPD_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SBMPD_PYTHON3)
  find_program(SBMPD_PYTHON3 NAMES python3)
endif()
add_test(NAME structure.include_cycles_self_test
         COMMAND ${SBMPD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_include_cycles.py --self-test)
add_test(NAME structure.include_cycles
         COMMAND ${SBMPD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_include_cycles.py ${SBMPD_SOURCE_DIR})
set_tests_properties(structure.include_cycles_self_test structure.include_cycles PROPERTIES TIMEOUT 30)
