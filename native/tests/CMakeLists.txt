find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find the HumanML3D reference data at $FLOWMOTION_REFERENCE_DATA or here; where neither
# exists they skip with a message (see test_support.hpp).
set(FLOWMOTION_DEFAULT_REFERENCE_DATA "${PROJECT_SOURCE_DIR}/../shared/data/humanml3d-ref")

# One test executable per area, mirroring native/src/<area>, linked to that area's library only:
# CTest runs every test in its own process, and LibTorch's start-up would otherwise be paid by each.
set(library_motion flowmotion_motion)
set(library_corpus flowmotion_corpus)
set(library_model flowmotion_model flowmotion_corpus)  # the dataset tests read a procedural corpus
set(library_evaluation flowmotion_evaluation)
foreach(area motion corpus model evaluation)
  file(GLOB_RECURSE area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT area_sources)
    continue()
  endif()
  add_executable(test_${area} ${area_sources})
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${area} PRIVATE ${library_${area}} GTest::gtest_main)
  target_compile_definitions(test_${area} PRIVATE
    FLOWMOTION_DEFAULT_REFERENCE_DATA="${FLOWMOTION_DEFAULT_REFERENCE_DATA}")
  gtest_discover_tests(test_${area} DISCOVERY_TIMEOUT 60)
endforeach()

if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_subdirectory(fuzz)
endif()
