find_package(Torch REQUIRED)
find_package(OpenEXR REQUIRED)

# One library per area so that work in one area cannot break the build of another; headers mirror
# the sources (include/flowmotion/<area>/), and include/flowmotion/common/ holds what every area shares:
#   motion:     skeleton, quaternions, features, NPY/BVH/EXR (no LibTorch)
#   measures:   jitter, foot skating and ground contact, action measures (no LibTorch; the corpus's
#               plausibility filter uses them too)
#   corpus:     procedural motion generator, BVH import, captions, label definitions
#   model:      dataset loader, text encoder, network, flow matching, trainer, sampler (LibTorch)
#   evaluation: FID and diversity, label accuracy, the evaluator network (LibTorch; reads the corpus's labels)
file(GLOB FLOWMOTION_MOTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/motion/*.cpp)
add_library(flowmotion_motion STATIC ${FLOWMOTION_MOTION_SOURCES})
target_include_directories(flowmotion_motion PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flowmotion_motion PUBLIC OpenEXR::OpenEXR)
target_compile_options(flowmotion_motion PRIVATE -Wall -Wextra)

file(GLOB FLOWMOTION_MEASURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/evaluation/measures/*.cpp)
add_library(flowmotion_measures STATIC ${FLOWMOTION_MEASURES_SOURCES})
target_link_libraries(flowmotion_measures PUBLIC flowmotion_motion)
target_compile_options(flowmotion_measures PRIVATE -Wall -Wextra)

file(GLOB FLOWMOTION_CORPUS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/corpus/*.cpp)
add_library(flowmotion_corpus STATIC ${FLOWMOTION_CORPUS_SOURCES})
target_link_libraries(flowmotion_corpus PUBLIC flowmotion_measures)
target_compile_options(flowmotion_corpus PRIVATE -Wall -Wextra)

file(GLOB FLOWMOTION_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/model/*.cpp)
add_library(flowmotion_model STATIC ${FLOWMOTION_MODEL_SOURCES})
target_link_libraries(flowmotion_model PUBLIC flowmotion_motion ${TORCH_LIBRARIES} dl)
# Data-parallel training uses LibTorch's ProcessGroupGloo, whose header needs Gloo's (libgloo-dev)
# and is compiled only with USE_C10D_GLOO; its code is in libtorch_cpu, which links libgloo.
find_path(GLOO_INCLUDE_DIR gloo/context.h REQUIRED)
find_library(GLOO_LIBRARY gloo REQUIRED)
target_include_directories(flowmotion_model PRIVATE ${GLOO_INCLUDE_DIR})
target_link_libraries(flowmotion_model PRIVATE ${GLOO_LIBRARY})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/model/distributed.cpp PROPERTIES
                            COMPILE_DEFINITIONS USE_C10D_GLOO)
target_compile_options(flowmotion_model PRIVATE -Wall -Wextra)
# The tokenizer's lexicon is compiled in, so that nothing reads a data file at run time.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/model/lexicon.tsv)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/src/model/lexicon.tsv FLOWMOTION_LEXICON_TABLE)
configure_file(src/model/lexicon_table.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/lexicon_table.cpp @ONLY)
target_sources(flowmotion_model PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/lexicon_table.cpp)

file(GLOB FLOWMOTION_EVALUATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/evaluation/*.cpp)
add_library(flowmotion_evaluation STATIC ${FLOWMOTION_EVALUATION_SOURCES})
target_link_libraries(flowmotion_evaluation PUBLIC flowmotion_model flowmotion_corpus flowmotion_measures)
target_compile_options(flowmotion_evaluation PRIVATE -Wall -Wextra)

if(FLOWMOTION_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB FLOWMOTION_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bindings/*.cpp)
  pybind11_add_module(_native ${FLOWMOTION_BINDING_SOURCES})
  target_link_libraries(_native PRIVATE flowmotion_model flowmotion_evaluation flowmotion_corpus)
  set_target_properties(_native PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FLOWMOTION_PYTHON_OUTPUT_DIR})
endif()

if(FLOWMOTION_BUILD_TESTS)
  add_subdirectory(tests)
endif()
