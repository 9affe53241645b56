# End-to-end tests of `sbmpd library` (init, add, list, cuts, graph, compose) on synthetic takes
# made by `sbmpd synth`. Plain Python 3 (standard library only).
set(SBMPD_LIBRARY_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
foreach(case agree errors onset concurrent)
  add_test(NAME library_${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_library_cli.py
            ${SBMPD_EXE} ${SBMPD_LIBRARY_WORK}/${case} ${case})
  set_tests_properties(library_${case} PROPERTIES TIMEOUT 180)
endforeach()
# An add in pieces: `sbmpd library match` / `merge` and harness/library_add (local backend) give the
# library `sbmpd library add` gives; missing, duplicate, stale and damaged pieces are refused.
foreach(case pieces refused harness interrupt)
  add_test(NAME library_tasks_${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_library_tasks.py
            ${SBMPD_EXE} ${SBMPD_LIBRARY_WORK}/tasks_${case} ${case})
  set_tests_properties(library_tasks_${case} PROPERTIES TIMEOUT 180)
endforeach()
