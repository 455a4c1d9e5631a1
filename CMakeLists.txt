cmake_minimum_required(VERSION 3.18)
project(autodt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AUTODT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AUTODT_BUILD_PYTHON "Build the pybind11 module for Blender's Python" ON)
option(AUTODT_FUZZ "Also build the libFuzzer targets (clang; see scripts/fuzz.sh)" OFF)
option(AUTODT_USE_CCACHE "Compile through ccache when it is installed" ON)

if(AUTODT_USE_CCACHE)
  find_program(AUTODT_CCACHE ccache)
  if(AUTODT_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${AUTODT_CCACHE})
  endif()
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Where the GoogleTest suite finds the real shape sets; tests skip when it is absent.
set(AUTODT_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of shape-set archives")

if(AUTODT_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(native)
if(AUTODT_BUILD_TESTS AND AUTODT_BUILD_PYTHON)
  add_subdirectory(batch_tests)
endif()
