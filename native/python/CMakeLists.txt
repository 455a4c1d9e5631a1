# The pybind11 module `_autodt`, built for the Python that Blender embeds (Debian's Blender uses the
# system /usr/bin/python3; another Blender needs -DAUTODT_PYTHON_EXECUTABLE=its python). It lands in
# build/python/autodt/ beside the pure-Python package `autodt`, so PYTHONPATH=build/python works.
set(AUTODT_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter whose ABI the module targets")
set(Python3_EXECUTABLE ${AUTODT_PYTHON_EXECUTABLE} CACHE FILEPATH "" FORCE)
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(_autodt MODULE NO_EXTRAS module.cpp convert.cpp bind_mesh.cpp bind_lfd.cpp bind_vcgan.cpp)
target_link_libraries(_autodt PRIVATE autodt_all)
target_compile_options(_autodt PRIVATE -Wall -Wextra)
set(AUTODT_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/autodt)
set_target_properties(_autodt PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${AUTODT_PYTHON_PACKAGE_DIR})

# The pure-Python part of the package, copied next to the module at build time.
file(GLOB AUTODT_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/autodt/*.py)
set(AUTODT_PYTHON_COPIES)
foreach(src ${AUTODT_PYTHON_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${AUTODT_PYTHON_PACKAGE_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${AUTODT_PYTHON_PACKAGE_DIR}/${name}
                     DEPENDS ${src})
  list(APPEND AUTODT_PYTHON_COPIES ${AUTODT_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(autodt_python_package ALL DEPENDS ${AUTODT_PYTHON_COPIES})
add_dependencies(_autodt autodt_python_package)
