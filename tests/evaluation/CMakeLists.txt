# End-to-end tests of the evaluation: `sbmpd tgt` and `sbmpd roc` on a synthetic capture (no
# Blender), and the benchmark (harness/benchmark): a tiny run on the built-in motions, and the CI
# gate (--quick on ../shared/mocap: fails when the default all-pairs AUC < 0.95). The benchmark
# tests need Blender and skip (77) without it or without ../shared.
set(SBMPD_EVAL_PYTHON /usr/bin/python3)
set(SBMPD_EVAL_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

add_test(NAME evaluation_tgt_roc
  COMMAND ${SBMPD_EVAL_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_tgt_roc.py
          ${SBMPD_EXE} ${SBMPD_SOURCE_DIR} ${SBMPD_EVAL_WORK}/tgt_roc)
set_tests_properties(evaluation_tgt_roc PROPERTIES TIMEOUT 120)

