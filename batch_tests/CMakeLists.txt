# The batch runner's tests (scripts/autodt_batch.py, addon/autodt_blender/core/batch/): Python, run in
# the Python the module was built for (Debian's, which has python3-distributed), against the build's
# CLI and module. They share the small bars pair they make in build/batch_tests/data, hence the lock;
# the cluster test runs 2 workers, hence 2 processors.
foreach(name test_batch_plan test_batch_cluster)
  add_test(NAME ${name} COMMAND ${AUTODT_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py)
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "AUTODT_BUILD_DIR=${CMAKE_BINARY_DIR}" TIMEOUT 600
                                          RESOURCE_LOCK autodt_batch_data)
endforeach()
set_tests_properties(test_batch_cluster PROPERTIES PROCESSORS 2)
