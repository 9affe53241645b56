# The library: every core/<concern>/*.cc except tests (*_test.cc), benchmarks (*_bench.cc)
# and the CLI. Each concern folder holds foo.h / foo.cc / foo_test.cc side by side.
file(GLOB SBMPD_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
list(FILTER SBMPD_CORE_SOURCES EXCLUDE REGEX "(_test|_bench)\\.cc$")
list(FILTER SBMPD_CORE_SOURCES EXCLUDE REGEX "/(cli|python)/")
# Project data compiled into the library (core/io/embedded_files.h): the one copy is the file in
# the source tree; the generated source is rebuilt whenever one of them changes.
set(SBMPD_EMBEDDED_FILES
  core/keypoints/models/keypoint_models.json
  rigs/studio53.json
  rigs/joint_weights.json
  sbmpd.toml)
set(SBMPD_EMBEDDED_PATHS "")
foreach(rel IN LISTS SBMPD_EMBEDDED_FILES)
  list(APPEND SBMPD_EMBEDDED_PATHS ${CMAKE_SOURCE_DIR}/${rel})
endforeach()
set(SBMPD_EMBEDDED_SOURCE ${CMAKE_BINARY_DIR}/generated/embedded_files.cc)
add_custom_command(
  OUTPUT ${SBMPD_EMBEDDED_SOURCE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${SBMPD_EMBEDDED_SOURCE}
          "-DFILES=${SBMPD_EMBEDDED_FILES}" -P ${CMAKE_CURRENT_SOURCE_DIR}/io/embed_files.cmake
  DEPENDS ${SBMPD_EMBEDDED_PATHS} ${CMAKE_CURRENT_SOURCE_DIR}/io/embed_files.cmake
  COMMENT "Embedding project data files"
  VERBATIM)
add_library(sbmpd_core STATIC ${SBMPD_CORE_SOURCES} ${SBMPD_EMBEDDED_SOURCE})
set_target_properties(sbmpd_core PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
# The take library (core/library/) is an SQLite database: Debian's libsqlite3-dev.
find_package(SQLite3 REQUIRED)
# Hot float kernels: let sqrt vectorise (no errno) and unroll.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/similarity/distance_matrix.cc
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno")
# The streaming path's per-tile loops (filter, neighbourhood minima): -O3 vectorises them (no
# reassociation, and no FMA contraction in the AVX clones: every clone and the scalar tails give
# the same bits, so the values stay those of the dense path, which shares the filter).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/pipeline/streaming.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/similarity/temporal_filter.cc PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off")
# The cut gate's bound (core/matching/cut_gate.cc): vectorised sums in its AVX clones; no FMA
# contraction anywhere, so its exact distance keeps the bits of the scalar build.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/matching/cut_gate.cc
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")
target_include_directories(sbmpd_core PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(sbmpd_core PRIVATE -Wall -Wextra)
target_compile_definitions(sbmpd_core PUBLIC SBMPD_VERSION="${PROJECT_VERSION}")
target_link_libraries(sbmpd_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  tomlplusplus::tomlplusplus simdjson::simdjson TinyGLTF::TinyGLTF Threads::Threads SQLite::SQLite3)

# The executable: a thin CLI, one file per subcommand (self-registering, see cli/command.h).
file(GLOB SBMPD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
add_executable(sbmpd ${SBMPD_CLI_SOURCES})
target_link_libraries(sbmpd PRIVATE sbmpd_core CLI11::CLI11)
set_target_properties(sbmpd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Unit tests beside the code they test.
file(GLOB SBMPD_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cc)
add_executable(sbmpd_core_tests ${SBMPD_CORE_TESTS})
target_link_libraries(sbmpd_core_tests PRIVATE sbmpd_core GTest::gtest GTest::gtest_main)
target_compile_definitions(sbmpd_core_tests PRIVATE SBMPD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(sbmpd_core_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
include(GoogleTest)
gtest_discover_tests(sbmpd_core_tests DISCOVERY_TIMEOUT 60)

# Google Benchmark targets (run by hand or by harness/bench; never timed in tests).
file(GLOB SBMPD_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_bench.cc)
if(SBMPD_BENCHES)
  add_executable(sbmpd_bench ${SBMPD_BENCHES})
  target_link_libraries(sbmpd_bench PRIVATE sbmpd_core benchmark::benchmark benchmark::benchmark_main)
  set_target_properties(sbmpd_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

# `import sbmpd`: Python bindings over the pipeline layer (pybind11 from Debian), for Debian's
# Python (the one with numpy): build/python/sbmpd*.so, used with PYTHONPATH=build/python.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the bindings are built for")
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(pybind11_FOUND AND Python3_FOUND)
  pybind11_add_module(sbmpd_python NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/python/sbmpd_module.cc)
  target_link_libraries(sbmpd_python PRIVATE sbmpd_core)
  set_target_properties(sbmpd_python PROPERTIES OUTPUT_NAME sbmpd LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
else()
  message(STATUS "pybind11 or Python 3 development files not found: no Python bindings")
endif()
