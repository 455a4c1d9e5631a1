# The autodt native library (one static library per area), the CLI, the Python module and the tests.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Torch REQUIRED)

function(autodt_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/native/include
                                            PRIVATE ${PROJECT_SOURCE_DIR}/native/src)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
endfunction()

add_subdirectory(src/core)
add_subdirectory(src/io)
add_subdirectory(src/mesh)
add_subdirectory(src/render)
add_subdirectory(src/lfd)
add_subdirectory(src/acap)
add_subdirectory(src/synth)
add_subdirectory(src/eval)
add_subdirectory(src/vcgan)

# Everything the library offers, for the CLI, the Python module and the tests.
add_library(autodt_all INTERFACE)
target_link_libraries(autodt_all INTERFACE autodt_core autodt_io autodt_mesh autodt_acap autodt_synth autodt_eval)
target_link_libraries(autodt_all INTERFACE autodt_render)
target_link_libraries(autodt_all INTERFACE autodt_lfd)
target_link_libraries(autodt_all INTERFACE autodt_vcgan)

add_subdirectory(cli)
add_subdirectory(bench)
if(AUTODT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(AUTODT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
