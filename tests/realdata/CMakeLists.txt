# End-to-end tests on real capture data: Pose2Sim's demo trial (../shared/realdata/pose2sim_demo,
# BODY_25B, 4 cameras, reference TRC). Skipped (exit 77) when the shared folder is absent.
#
# Bounds, from measurement (sbmpd defaults vs Pose2Sim's reference TRC, 12 frames, 20 markers):
# median over markers of the per-marker median distance 0.26 mm, worst marker 0.79 mm (RWrist).
# What is left is the solver (ray least squares, undistorted, vs Pose2Sim's DLT on distorted
# pixels). Anything that changes which views a joint uses moves markers by >= 15 mm (measured with
# --max-reprojection-px 15 or 10: 20-36 mm), a left/right or model-map error by decimetres and an
# axis error by the body's size; the bounds (1 mm median, 2 mm worst marker) catch all of these and
# leave ~3x room for numerical changes in the solver.
find_program(SBMPD_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SBMPD_PYTHON3)
  find_program(SBMPD_PYTHON3 NAMES python3)
endif()
set(_cmp ${CMAKE_CURRENT_SOURCE_DIR}/compare_reference.py)
set(_work ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME realdata_pose2sim_associated_vs_reference
         COMMAND ${SBMPD_PYTHON3} ${_cmp} ${SBMPD_EXE} ${SBMPD_SHARED_DIR} ${_work}/associated pose-associated
                 --bound-mm 1.0 --max-marker-mm 2.0 --inject-bystanders)
add_test(NAME realdata_pose2sim_raw_vs_reference
         COMMAND ${SBMPD_PYTHON3} ${_cmp} ${SBMPD_EXE} ${SBMPD_SHARED_DIR} ${_work}/raw pose
                 --bound-mm 1.0 --max-marker-mm 2.0)
set_tests_properties(realdata_pose2sim_associated_vs_reference realdata_pose2sim_raw_vs_reference
                     PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)

# The real-data features of `sbmpd triangulate` on synthetic captures (no shared data needed).
add_test(NAME realdata_triangulate_cli
         COMMAND ${SBMPD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_triangulate_cli.py --sbmpd ${SBMPD_EXE})
set_tests_properties(realdata_triangulate_cli PROPERTIES TIMEOUT 120
                     ENVIRONMENT PYTHONPATH=${SBMPD_SOURCE_DIR}/harness)
