# One static library per concern folder, core/<folder>/*.cc except tests (*_test.cc) and
# benchmarks (*_bench.cc), declared below with the folders it may use (DEPS: what it includes and
# links) and the fixtures its tests and benchmarks may use besides (TEST_DEPS). The build checks
# every #include "core/..." against these declarations (tests/structure/check_layering.py): an
# include that reaches up, or a test in the wrong folder, fails `cmake --build`. The folders form
# no cycle (tests/structure/check_include_cycles.py).
set(SBMPD_LAYERS "")
set(SBMPD_FOLDER_LIBRARIES "")
function(sbmpd_folder name)
  cmake_parse_arguments(F "" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cc)
  list(FILTER sources EXCLUDE REGEX "(_test|_bench)\\.cc$")
  string(REPLACE ";" " " deps "${F_DEPS}")
  string(REPLACE ";" " " test_deps "${F_TEST_DEPS}")
  set(SBMPD_LAYERS "${SBMPD_LAYERS}${name}|${deps}|${test_deps}\n" PARENT_SCOPE)
  if(name STREQUAL "cli" OR name STREQUAL "python")
    return()  # the executable and the module, below
  endif()
  add_library(sbmpd_${name} STATIC ${sources} ${F_UNPARSED_ARGUMENTS})
  set_target_properties(sbmpd_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
  target_compile_options(sbmpd_${name} PRIVATE -Wall -Wextra)
  foreach(dep IN LISTS F_DEPS)
    target_link_libraries(sbmpd_${name} PUBLIC sbmpd_${dep})
  endforeach()
  add_dependencies(sbmpd_${name} sbmpd_layering)
  set(SBMPD_FOLDER_LIBRARIES ${SBMPD_FOLDER_LIBRARIES} sbmpd_${name} PARENT_SCOPE)
endfunction()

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

# The third-party libraries, for every folder (through sbmpd_io).
# The take library (core/library/) is an SQLite database: Debian's libsqlite3-dev.
find_package(SQLite3 REQUIRED)
add_library(sbmpd_third_party INTERFACE)
target_include_directories(sbmpd_third_party INTERFACE ${CMAKE_SOURCE_DIR})
target_compile_definitions(sbmpd_third_party INTERFACE SBMPD_VERSION="${PROJECT_VERSION}")
target_link_libraries(sbmpd_third_party INTERFACE Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  tomlplusplus::tomlplusplus simdjson::simdjson TinyGLTF::TinyGLTF Threads::Threads TBB::tbb SQLite::SQLite3)

sbmpd_folder(io ${SBMPD_EMBEDDED_SOURCE})
target_link_libraries(sbmpd_io PUBLIC sbmpd_third_party)
sbmpd_folder(config DEPS io)
sbmpd_folder(skeleton DEPS io)
sbmpd_folder(camera DEPS io TEST_DEPS synthetic)
sbmpd_folder(keypoints DEPS camera io skeleton TEST_DEPS synthetic)
sbmpd_folder(synthetic DEPS camera io keypoints skeleton)
sbmpd_folder(triangulation DEPS camera io keypoints skeleton TEST_DEPS synthetic)
sbmpd_folder(similarity DEPS io skeleton TEST_DEPS synthetic)
sbmpd_folder(matching DEPS io similarity skeleton TEST_DEPS synthetic)
sbmpd_folder(groundtruth DEPS io similarity)
sbmpd_folder(evaluation DEPS io)
sbmpd_folder(pipeline DEPS camera config evaluation groundtruth io keypoints matching similarity skeleton synthetic triangulation)
sbmpd_folder(library DEPS config io matching pipeline skeleton TEST_DEPS synthetic)
# The take library's checksums: SHA-256 from Nettle (Debian's nettle-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
target_link_libraries(sbmpd_library PRIVATE PkgConfig::NETTLE)
sbmpd_folder(cli DEPS config evaluation groundtruth io library matching pipeline similarity skeleton synthetic)
sbmpd_folder(python DEPS camera config evaluation groundtruth io keypoints matching pipeline skeleton triangulation)

# The layering check: runs on every build whose core/ sources changed, before any folder compiles.
file(WRITE ${CMAKE_BINARY_DIR}/layers.txt "${SBMPD_LAYERS}")
file(GLOB_RECURSE SBMPD_ALL_CORE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
find_program(SBMPD_LAYERING_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/layering.ok
  COMMAND ${SBMPD_LAYERING_PYTHON} ${CMAKE_SOURCE_DIR}/tests/structure/check_layering.py ${CMAKE_SOURCE_DIR}
          ${CMAKE_BINARY_DIR}/layers.txt ${CMAKE_BINARY_DIR}/layering.ok
  DEPENDS ${SBMPD_ALL_CORE_FILES} ${CMAKE_BINARY_DIR}/layers.txt ${CMAKE_SOURCE_DIR}/tests/structure/check_layering.py
  COMMENT "Checking core/'s layers (core/CMakeLists.txt sbmpd_folder)"
  VERBATIM)
add_custom_target(sbmpd_layering DEPENDS ${CMAKE_BINARY_DIR}/layering.ok)

# Per-file flags (source properties are per directory: the folders' libraries are made here).
# Hot float kernels: let sqrt vectorise (no errno) and unroll.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/similarity/distance_matrix.cc
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno")
# The streaming path's per-tile loops (filter, neighbourhood minima): -O3 vectorises them (no
# reassociation, and no FMA contraction in the AVX clones: every clone and the scalar tails give
# the same bits, so the values stay those of the dense path, which shares the filter).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/pipeline/streaming.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/window_kernels.cc ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/compact_cuts.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/similarity/temporal_filter.cc PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off")
# The cut gate's bound (core/matching/cut_gate.cc): vectorised sums in its AVX clones; no FMA
# contraction anywhere, so its exact distance keeps the bits of the scalar build.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/matching/cut_gate.cc
  PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")

# Everything at once, for the executable, the module, the tests and the fuzzers.
add_library(sbmpd_core INTERFACE)
target_link_libraries(sbmpd_core INTERFACE ${SBMPD_FOLDER_LIBRARIES})

# The executable: a thin CLI, one file per subcommand (self-registering, see cli/command.h).
file(GLOB SBMPD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cc)
list(FILTER SBMPD_CLI_SOURCES EXCLUDE REGEX "_test\\.cc$")
add_executable(sbmpd ${SBMPD_CLI_SOURCES})
target_link_libraries(sbmpd PRIVATE sbmpd_core CLI11::CLI11)
set_target_properties(sbmpd PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Unit tests beside the code they test.
file(GLOB SBMPD_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cc)
add_executable(sbmpd_core_tests ${SBMPD_CORE_TESTS})
target_link_libraries(sbmpd_core_tests PRIVATE sbmpd_core CLI11::CLI11 GTest::gtest GTest::gtest_main)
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
