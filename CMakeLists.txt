cmake_minimum_required(VERSION 3.18)
# The version's one home is the VERSION file: the bindings get it from here, pyproject.toml reads
# it, and a test checks the add-on's restated bl_info against it.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION FLOWMOTION_VERSION LIMIT_COUNT 1)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION)
project(flowmotion VERSION ${FLOWMOTION_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FLOWMOTION_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FLOWMOTION_BUILD_PYTHON "Build the pybind11 module into python/flowmotion" ON)
# Where the compiled Python module goes; setup.py points it into its build tree.
set(FLOWMOTION_PYTHON_OUTPUT_DIR "${PROJECT_SOURCE_DIR}/python/flowmotion" CACHE PATH
    "Directory that receives the compiled _native module")

if(FLOWMOTION_BUILD_TESTS)
  enable_testing()  # here, so that ctest in the build root sees every suite
endif()
add_subdirectory(native)
if(FLOWMOTION_BUILD_PYTHON)
  target_compile_definitions(_native PRIVATE FLOWMOTION_VERSION="${PROJECT_VERSION}")
endif()
