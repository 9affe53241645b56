# Tests of the built-in motions (harness/make_motions), the BVH forward kinematics and units
# (sbmpd_harness.bvh, sbmpd_harness.units) and the batch exporter's skip / hash / cancel logic
# (harness/export_batch, with a fake exporter, no Blender). Plain Python: Debian's /usr/bin/python3
# with numpy; the tests import the harness package from harness/ (PYTHONPATH).
set(SBMPD_MOTIONS_PYTHON /usr/bin/python3)
set(SBMPD_MOTIONS_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

add_test(NAME motions_make_motions
  COMMAND ${SBMPD_MOTIONS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_make_motions.py
          ${SBMPD_SOURCE_DIR} ${SBMPD_MOTIONS_WORK}/make_motions)
add_test(NAME motions_bvh_fk
  COMMAND ${SBMPD_MOTIONS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_bvh_fk.py ${SBMPD_SOURCE_DIR})
add_test(NAME motions_units_config
  COMMAND ${SBMPD_MOTIONS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_units_config.py ${SBMPD_MOTIONS_WORK}/units_config)
add_test(NAME motions_shared_mocap
  COMMAND ${SBMPD_MOTIONS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_shared_mocap.py
          ${SBMPD_SOURCE_DIR} ${SBMPD_SHARED_DIR} ${SBMPD_MOTIONS_WORK}/shared_mocap)
set_tests_properties(motions_shared_mocap PROPERTIES SKIP_RETURN_CODE 77)
set_tests_properties(motions_make_motions motions_bvh_fk motions_units_config motions_shared_mocap
  PROPERTIES TIMEOUT 120)
add_test(NAME motions_export_batch
  COMMAND ${SBMPD_MOTIONS_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_export_batch.py
          ${SBMPD_SOURCE_DIR} ${SBMPD_MOTIONS_WORK}/export_batch)
set_tests_properties(motions_export_batch PROPERTIES TIMEOUT 180)
set_tests_properties(motions_make_motions motions_bvh_fk motions_units_config motions_shared_mocap
  motions_export_batch PROPERTIES ENVIRONMENT PYTHONPATH=${SBMPD_SOURCE_DIR}/harness)
