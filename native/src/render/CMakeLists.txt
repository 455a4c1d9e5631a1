find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
endif()
if(NOT OSMESA_FOUND)
  message(FATAL_ERROR "OSMesa (offscreen Mesa) not found through pkg-config: install it with "
                      "`apt-get install libosmesa6-dev pkg-config` (or run scripts/install-deps.sh)")
endif()
find_package(ZLIB)
if(NOT ZLIB_FOUND)
  message(FATAL_ERROR "zlib not found: install it with `apt-get install zlib1g-dev` (or run scripts/install-deps.sh)")
endif()

autodt_library(autodt_render renderer.cpp render_common.cpp silhouette_rasterizer.cpp osmesa_renderer.cpp png.cpp)
# GL's vertex arithmetic is reproduced rounding by rounding: no fused multiply-adds but the explicit ones.
set_source_files_properties(silhouette_rasterizer.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(autodt_render PUBLIC autodt_core autodt_io autodt_mesh Eigen3::Eigen
                                    PRIVATE PkgConfig::OSMESA ZLIB::ZLIB)
