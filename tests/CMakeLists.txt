# End-to-end tests of the CLI and of the Blender export. Each subfolder with a CMakeLists.txt
# registers its own tests; SBMPD_EXE and SBMPD_SOURCE_DIR are available to them.
set(SBMPD_EXE $<TARGET_FILE:sbmpd>)
set(SBMPD_SOURCE_DIR ${CMAKE_SOURCE_DIR})
set(SBMPD_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared CACHE PATH "The ../shared folder (mocap, real data)")
file(GLOB SBMPD_TEST_DIRS CONFIGURE_DEPENDS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${SBMPD_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
