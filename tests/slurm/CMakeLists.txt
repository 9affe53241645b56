# Tests of the Slurm backend (issue 14, sbmpd_harness.backend, docs/slurm.md). slurm_backend needs
# no cluster (a scripted stand-in for the Slurm commands). slurm_cluster starts a real one-node
# cluster (harness/slurm-cluster, its own folder and ports) and runs harness/export_batch on it
# with the fake exporter (no Blender), and harness/library_add with sbmpd; it skips (77) when not
# root or Slurm / munge are missing.
set(SBMPD_SLURM_PYTHON /usr/bin/python3)
set(SBMPD_SLURM_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
add_test(NAME slurm_backend
  COMMAND ${SBMPD_SLURM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_backend.py ${SBMPD_SLURM_WORK}/backend)
add_test(NAME slurm_cluster
  COMMAND ${SBMPD_SLURM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_cluster.py ${SBMPD_SOURCE_DIR}
          ${SBMPD_SLURM_WORK}/cluster ${SBMPD_EXE})
set_tests_properties(slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
set_tests_properties(slurm_backend PROPERTIES TIMEOUT 120)
set_tests_properties(slurm_cluster PROPERTIES TIMEOUT 300)
set_tests_properties(slurm_backend slurm_cluster PROPERTIES ENVIRONMENT PYTHONPATH=${SBMPD_SOURCE_DIR}/harness)
