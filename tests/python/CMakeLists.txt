# `import sbmpd` (core/python/): the bindings give what the commands give, on the same inputs.
if(TARGET sbmpd_python)
  add_test(NAME python_bindings
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_bindings.py ${SBMPD_EXE} ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(python_bindings PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python:${SBMPD_SOURCE_DIR}/harness")
endif()
