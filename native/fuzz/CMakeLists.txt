# libFuzzer targets (scripts/fuzz.sh configures a clang build with -DAUTODT_FUZZ=ON and the
# sanitizers; not part of the normal build or CI). One target per reader of untrusted files.
set(AUTODT_FUZZ_LINK -fsanitize=fuzzer)

foreach(format obj off ply stl)
  add_executable(fuzz_mesh_${format} fuzz_mesh.cpp)
  target_compile_definitions(fuzz_mesh_${format} PRIVATE AUTODT_FUZZ_EXTENSION=".${format}")
  target_link_libraries(fuzz_mesh_${format} PRIVATE autodt_mesh)
  target_link_options(fuzz_mesh_${format} PRIVATE ${AUTODT_FUZZ_LINK})
endforeach()

add_executable(fuzz_npy fuzz_npy.cpp)
target_link_libraries(fuzz_npy PRIVATE autodt_io)
target_link_options(fuzz_npy PRIVATE ${AUTODT_FUZZ_LINK})

add_executable(fuzz_lfd fuzz_lfd.cpp)
target_link_libraries(fuzz_lfd PRIVATE autodt_lfd)
target_link_options(fuzz_lfd PRIVATE ${AUTODT_FUZZ_LINK})

# The manifest reader is compiled in directly: the rest of autodt_vcgan needs libtorch.
find_package(ZLIB REQUIRED)
add_library(autodt_fuzz_manifest STATIC ${PROJECT_SOURCE_DIR}/native/src/vcgan/model_files.cpp
                                        ${PROJECT_SOURCE_DIR}/native/src/vcgan/config.cpp)
target_include_directories(autodt_fuzz_manifest PUBLIC ${PROJECT_SOURCE_DIR}/native/src)
target_link_libraries(autodt_fuzz_manifest PUBLIC autodt_core autodt_io autodt_proxy nlohmann_json::nlohmann_json ZLIB::ZLIB)
add_executable(fuzz_manifest fuzz_manifest.cpp)
target_link_libraries(fuzz_manifest PRIVATE autodt_fuzz_manifest)
target_link_options(fuzz_manifest PRIVATE ${AUTODT_FUZZ_LINK})

# The seed corpus writer: an ordinary program (no fuzzer main).
add_executable(autodt-fuzz-seeds make_seeds.cpp)
target_link_libraries(autodt-fuzz-seeds PRIVATE autodt_mesh autodt_io autodt_lfd autodt_fuzz_manifest)
