# End-to-end tests of the match-point subcommands (matchpoints, graph, loops, compose, cost) on
# synthetic captures made by `sbmpd synth`. Debian's Python 3 with the harness package
# (sbmpd_harness.skeleton_io, numpy) on PYTHONPATH.
set(SBMPD_MATCHING_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
foreach(case matchpoints graph loops compose cost)
  add_test(NAME matching_${case}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_matching_cli.py
            ${SBMPD_EXE} ${SBMPD_MATCHING_WORK}/${case} ${case})
  set_tests_properties(matching_${case} PROPERTIES TIMEOUT 120
    ENVIRONMENT PYTHONPATH=${SBMPD_SOURCE_DIR}/harness)
endforeach()

# The playlist preview (blender_scripts/preview_playlist.py): its plain functions with the system
# Python, and a small stick-figure render in Blender (skipped, 77, without Blender).
add_test(NAME matching_preview_plain
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_preview.py ${SBMPD_SOURCE_DIR} plain)
add_test(NAME matching_preview_blender
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_preview.py ${SBMPD_SOURCE_DIR} blender
          ${SBMPD_EXE} ${SBMPD_MATCHING_WORK}/preview)
set_tests_properties(matching_preview_plain matching_preview_blender PROPERTIES TIMEOUT 300)
# The preview's alignment (blender_scripts/sbmpd_alignment.py) against the core's, through `import sbmpd`.
if(TARGET sbmpd_python)
  add_test(NAME matching_preview_twin
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_preview.py ${SBMPD_SOURCE_DIR} twin
            ${SBMPD_MATCHING_WORK}/preview_twin)
  set_tests_properties(matching_preview_twin PROPERTIES TIMEOUT 120
    ENVIRONMENT PYTHONPATH=${CMAKE_BINARY_DIR}/python)
endif()
set_tests_properties(matching_preview_blender PROPERTIES SKIP_RETURN_CODE 77)
