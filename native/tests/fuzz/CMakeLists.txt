# libFuzzer targets (clang only, not part of `make test`: `make fuzz` builds and runs them, see each source).
# The parser sources are compiled into each target so that they carry the fuzzer's instrumentation;
# what they call besides (LibTorch, OpenEXR, the rest of the libraries) is linked as built.
set(motion_src ${PROJECT_SOURCE_DIR}/native/src/motion)
set(model_src ${PROJECT_SOURCE_DIR}/native/src/model)
set(fuzz_npy_sources ${motion_src}/npy.cpp ${motion_src}/file_bytes.cpp ${motion_src}/array.cpp)
set(fuzz_bvh_sources ${motion_src}/bvh.cpp ${motion_src}/quaternion.cpp ${motion_src}/skeleton.cpp
    ${motion_src}/file_bytes.cpp ${motion_src}/array.cpp)
set(fuzz_exr_sources ${motion_src}/exr.cpp ${motion_src}/array.cpp)
set(fuzz_exr_libraries OpenEXR::OpenEXR)
set(fuzz_checkpoint_sources ${model_src}/checkpoint_archive.cpp ${model_src}/pickle_check.cpp ${model_src}/sha256.cpp ${model_src}/flow_model.cpp
    ${PROJECT_SOURCE_DIR}/native/src/evaluation/evaluator.cpp)
set(fuzz_checkpoint_libraries flowmotion_evaluation)
foreach(target fuzz_npy fuzz_bvh fuzz_exr fuzz_checkpoint)
  add_executable(${target} EXCLUDE_FROM_ALL ${target}.cpp ${${target}_sources})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/native/include)
  target_link_libraries(${target} PRIVATE ${${target}_libraries})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()

# Small valid files for each target to start from (fuzz_seeds DIR).
add_executable(fuzz_seeds EXCLUDE_FROM_ALL fuzz_seeds.cpp)
target_include_directories(fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/native/tests)
target_link_libraries(fuzz_seeds PRIVATE flowmotion_evaluation)
