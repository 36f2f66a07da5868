# The CMake package of impmap's C interface: `find_package(impmap CONFIG REQUIRED)` gives
# `impmap::impmap` (the shared library) and `impmap::impmap_static`, with the include folder
# holding impmap.h and impmap.hpp.
#
# The library itself is built by cargo (`cargo build --release -p impmap-c`); this project
# packages what cargo built. Configure it, then either point consumers at this build folder
# (`-Dimpmap_DIR=<build>`) or `cmake --install <build> --prefix <prefix>` and point them at the
# prefix (`-DCMAKE_PREFIX_PATH=<prefix>`).
cmake_minimum_required(VERSION 3.16)
project(impmap VERSION 0.1.0 LANGUAGES C)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(IMPMAP_LIBRARY_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../target/release"
    CACHE PATH "Folder holding the cargo-built libimpmap_c.so and libimpmap_c.a")
set(_impmap_include "${CMAKE_CURRENT_SOURCE_DIR}/include")
foreach(_lib libimpmap_c.so libimpmap_c.a)
  if(NOT EXISTS "${IMPMAP_LIBRARY_DIR}/${_lib}")
    message(FATAL_ERROR "${IMPMAP_LIBRARY_DIR}/${_lib} does not exist: build it first with "
                        "`cargo build --release -p impmap-c`, or set IMPMAP_LIBRARY_DIR to the folder holding it")
  endif()
endforeach()

# The package as seen from this build folder: absolute paths into the source and cargo's output.
set(IMPMAP_CONFIG_INCLUDE_DIR "${_impmap_include}")
set(IMPMAP_CONFIG_LIB_DIR "${IMPMAP_LIBRARY_DIR}")
configure_file(cmake/impmapConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/impmapConfig.cmake" @ONLY)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/impmapConfigVersion.cmake"
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)

# The installed package: paths relative to the config file's own folder.
set(IMPMAP_CONFIG_INCLUDE_DIR "\${_impmap_prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
set(IMPMAP_CONFIG_LIB_DIR "\${_impmap_prefix}/${CMAKE_INSTALL_LIBDIR}")
configure_file(cmake/impmapConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/install/impmapConfig.cmake" @ONLY)

install(FILES "${_impmap_include}/impmap.h" "${_impmap_include}/impmap.hpp"
        DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
install(FILES "${IMPMAP_LIBRARY_DIR}/libimpmap_c.so" "${IMPMAP_LIBRARY_DIR}/libimpmap_c.a"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/install/impmapConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/impmapConfigVersion.cmake"
        DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/impmap")
