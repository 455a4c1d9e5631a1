find_package(ZLIB REQUIRED)
# at::parallel_for is a header template: compiled without OpenMP it runs every range on the calling
# thread (the mesh convolutions, Adam and the transfer loops were single-threaded). libtorch is built
# on GCC's libgomp, so the library takes GCC's OpenMP; other compilers (the clang fuzz build) keep
# the serial loops rather than load a second OpenMP runtime.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  set(AUTODT_VCGAN_OPENMP OpenMP::OpenMP_CXX)
endif()
autodt_library(autodt_vcgan allocator.cpp mesh_conv_kernels.cpp mesh_conv.cpp adam.cpp networks.cpp stage_reporter.cpp stages.cpp distances.cpp prepare.cpp features.cpp model_files.cpp module_io.cpp config.cpp transfer_methods.cpp choice.cpp training_lock.cpp
               train.cpp model.cpp)
target_link_libraries(autodt_vcgan PUBLIC autodt_core autodt_mesh autodt_acap autodt_match autodt_direct autodt_proxy autodt_lfd PRIVATE autodt_io autodt_eval ${TORCH_LIBRARIES} ZLIB::ZLIB
                      nlohmann_json::nlohmann_json ${AUTODT_VCGAN_OPENMP})

# Benchmark helper for scripts/bench-vcgan-quality.sh (needs the private networks).
add_executable(autodt-vcgan-bench tools/vcgan_bench.cpp)
target_include_directories(autodt-vcgan-bench PRIVATE ${PROJECT_SOURCE_DIR}/native/src)
target_link_libraries(autodt-vcgan-bench PRIVATE autodt_vcgan ${TORCH_LIBRARIES})
