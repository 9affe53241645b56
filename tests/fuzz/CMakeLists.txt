# libFuzzer targets for every reader of untrusted input (issue 12; docs/limits.md says how to run
# them long). Built only with clang, which has libFuzzer (Debian: clang-14 + libclang-rt-14-dev);
# the normal gcc build skips this folder. harness/fuzz configures build-asan/ with clang,
# AddressSanitizer, UndefinedBehaviorSanitizer and -fsanitize=fuzzer-no-link on the library, so
# that the fuzzers see its coverage.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  return()
endif()

set(SBMPD_FUZZ_TARGETS calibration openpose keypoint_models skeleton_csv trc npy glb clip_set playlist script library)
foreach(target ${SBMPD_FUZZ_TARGETS})
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_targets.cc)
  target_compile_definitions(fuzz_${target} PRIVATE SBMPD_FUZZ_${target})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${target} PRIVATE sbmpd_core)
  set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()

add_executable(sbmpd_fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cc)
target_link_libraries(sbmpd_fuzz_seeds PRIVATE sbmpd_core)
set_target_properties(sbmpd_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)

# The crashes found so far, kept as regression inputs (tests/fuzz/regressions/<target>/): each
# target runs them once in CTest (no fuzzing, a few seconds).
add_custom_target(sbmpd_fuzz_all)
add_dependencies(sbmpd_fuzz_all sbmpd_fuzz_seeds)
foreach(target ${SBMPD_FUZZ_TARGETS})
  add_dependencies(sbmpd_fuzz_all fuzz_${target})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    add_test(NAME fuzz.regressions.${target}
      COMMAND ${CMAKE_BINARY_DIR}/fuzz/fuzz_${target} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  endif()
endforeach()
