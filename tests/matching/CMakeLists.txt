# End-to-end tests of the match-point subcommands (matchpoints, graph, loops, compose, cost) on
# synthetic captures made by `sbmpd synth`. Plain Python 3 (standard library only).
set(SBMPD_MATCHING_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
foreach(case matchpoints graph loops compose cost)
  add_test(NAME matching_${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_matching_cli.py
            ${SBMPD_EXE} ${SBMPD_MATCHING_WORK}/${case} ${case})
  set_tests_properties(matching_${case} PROPERTIES TIMEOUT 120)
endforeach()
