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
# The layers of core/ (core/CMakeLists.txt sbmpd_folder): the build itself runs the check (an
# upward include or a test in the wrong folder fails `cmake --build`); here its self-test (an
# upward include, a test reaching into a folder it does not declare, an undeclared folder are each
# refused) and the check on this tree.
add_test(NAME structure.layering_self_test
         COMMAND ${SBMPD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py --self-test)
add_test(NAME structure.layering
         COMMAND ${SBMPD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py ${SBMPD_SOURCE_DIR} ${CMAKE_BINARY_DIR}/layers.txt)
set_tests_properties(structure.layering_self_test structure.layering PROPERTIES TIMEOUT 30)
