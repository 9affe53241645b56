# Tests of blender_scripts/sbmpd_render.py: headless renders of a tiny scene (a cube, two
# cameras) inside Debian's Blender, and the PNG / contact-sheet code (numpy + Pillow) outside it.
set(SBMPD_RENDER_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
add_test(NAME render_contact_sheet
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_contact_sheet.py
          ${SBMPD_SOURCE_DIR} ${SBMPD_RENDER_WORK}/contact_sheet)
set_tests_properties(render_contact_sheet PROPERTIES TIMEOUT 60 ENVIRONMENT PYTHONPATH=${SBMPD_SOURCE_DIR}/harness)

find_program(SBMPD_BLENDER blender)
if(SBMPD_BLENDER)
  add_test(NAME render_blender_views
    COMMAND ${SBMPD_BLENDER} -b --factory-startup --python-exit-code 1
            -P ${CMAKE_CURRENT_SOURCE_DIR}/test_render_blender.py --
            ${SBMPD_SOURCE_DIR} ${SBMPD_RENDER_WORK}/blender_views)
  set_tests_properties(render_blender_views PROPERTIES TIMEOUT 60
    PASS_REGULAR_EXPRESSION "test_render_blender: OK")
else()
  message(STATUS "blender not found: render_blender_views test not registered")
endif()
