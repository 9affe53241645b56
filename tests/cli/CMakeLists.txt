# End-to-end tests of the sbmpd CLI on files (synthetic captures made by `sbmpd synth`).
add_test(NAME cli.end_to_end
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py --sbmpd ${SBMPD_EXE})
# RUN_SERIAL: under the sanitizer build (harness/test-sanitizers) its commands are several times
# slower, and beside other tests they could pass the per-command timeout.
set_tests_properties(cli.end_to_end PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
# sbmpd triangulate --people N on synthetic captures of several performers (issue 26).
add_test(NAME cli.people
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_people.py ${SBMPD_EXE} ${CMAKE_CURRENT_BINARY_DIR}/people)
set_tests_properties(cli.people PROPERTIES TIMEOUT 300)
