find_package(GTest REQUIRED)
include(GoogleTest)

# Unpacked real shape sets live here (the archives are in AUTODT_SHARED_DATA_DIR).
set(AUTODT_TEST_DATA_CACHE ${CMAKE_BINARY_DIR}/data)

add_library(autodt_test_support STATIC test_data.cpp)
target_link_libraries(autodt_test_support PUBLIC autodt_all GTest::gtest)
target_compile_definitions(autodt_test_support PRIVATE
  AUTODT_SHARED_DATA_DIR="${AUTODT_SHARED_DATA_DIR}"
  AUTODT_TEST_DATA_CACHE="${AUTODT_TEST_DATA_CACHE}"
  AUTODT_CLI_PATH="$<TARGET_FILE:autodt>")

# autodt_add_test(NAME source.cpp... [LIBS lib...] [ONE_PROCESS]): one GoogleTest executable, registered
# with ctest one test case per ctest test, or with ONE_PROCESS as a single ctest test, for suites whose
# cases share a fixture that is expensive to set up once per process (a trained model).
function(autodt_add_test name)
  cmake_parse_arguments(T "ONE_PROCESS" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE autodt_test_support GTest::gtest_main ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${name} autodt)
  if(T_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT 900)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  endif()
endfunction()

autodt_add_test(test_mesh test_mesh.cpp)
autodt_add_test(test_part_ties test_part_ties.cpp)
autodt_add_test(test_cli_core test_cli_core.cpp)
autodt_add_test(test_render test_render.cpp)
autodt_add_test(test_render_raster test_render_raster.cpp)
autodt_add_test(test_lfd test_lfd.cpp)
autodt_add_test(test_lfd_cli test_lfd_cli.cpp)
autodt_add_test(test_lfd_data test_lfd_data.cpp)
autodt_add_test(test_acap test_acap.cpp)
autodt_add_test(test_acap_real test_acap_real.cpp)
autodt_add_test(test_acap_cli test_acap_cli.cpp)
autodt_add_test(test_proxy test_proxy.cpp)
autodt_add_test(test_eval_synth test_eval_synth.cpp)
autodt_add_test(test_eval_score test_eval_score.cpp)
autodt_add_test(test_eval_render test_eval_render.cpp)
autodt_add_test(test_eval_baselines test_eval_baselines.cpp)
autodt_add_test(test_vcgan_nets test_vcgan_nets.cpp LIBS ${TORCH_LIBRARIES})
target_include_directories(test_vcgan_nets PRIVATE ${PROJECT_SOURCE_DIR}/native/src)
autodt_add_test(test_vcgan_config test_vcgan_config.cpp)
target_compile_definitions(test_vcgan_config PRIVATE AUTODT_README="${PROJECT_SOURCE_DIR}/README.md")
autodt_add_test(test_vcgan_train test_vcgan_train.cpp ONE_PROCESS)
target_include_directories(test_vcgan_train PRIVATE ${PROJECT_SOURCE_DIR}/native/src)
autodt_add_test(test_match test_match.cpp)
autodt_add_test(test_hostile test_hostile.cpp)
autodt_add_test(test_direct test_direct.cpp)
