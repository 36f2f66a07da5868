# The C and C++ tests and the benchmark of impmap's C interface, built against the installed
# or build-folder CMake package (find_package(impmap CONFIG REQUIRED)), with -Wall -Wextra
# -Werror. IMPMAP_SANITIZE=ON builds everything under AddressSanitizer and
# UndefinedBehaviorSanitizer except what counts allocations (sanitizers replace malloc) and the
# benchmark; OFF builds those two. tools/test-suites/c.sh configures both and runs ctest.
cmake_minimum_required(VERSION 3.16)
project(impmap_c_tests LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(impmap CONFIG REQUIRED)

option(IMPMAP_SANITIZE "Build the tests under AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
set(IMPMAP_REPO_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../../.." CACHE PATH "The repository (robots/, scenarios/)")
set(IMPMAP_BIN "${IMPMAP_REPO_ROOT}/target/release/impmap" CACHE FILEPATH "The impmap command-line tool")
set(IMPMAP_REFERENCE_LOOP "${IMPMAP_REPO_ROOT}/target/release/examples/reference_loop" CACHE FILEPATH
    "The Rust reference loop (cargo build --release -p impmap-c --example reference_loop)")
get_filename_component(IMPMAP_REPO_ROOT "${IMPMAP_REPO_ROOT}" ABSOLUTE)

add_compile_options(-Wall -Wextra -Werror)
if(IMPMAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()

function(impmap_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE impmap::impmap m)
  add_test(NAME ${name} COMMAND ${name} ${ARGN})
endfunction()

if(IMPMAP_SANITIZE)
  impmap_test(c_smoke tests/smoke.c)
  impmap_test(ros2_loop tests/ros2_loop.cpp "${IMPMAP_REPO_ROOT}" "${IMPMAP_REFERENCE_LOOP}" "${CMAKE_CURRENT_BINARY_DIR}")
  impmap_test(franka_callback tests/franka_callback.cpp "${IMPMAP_REPO_ROOT}")
  impmap_test(bad_input tests/bad_input.cpp "${IMPMAP_REPO_ROOT}")
  impmap_test(cli_agreement tests/cli_agreement.cpp "${IMPMAP_REPO_ROOT}" "${IMPMAP_BIN}")
else()
  # Statically linked, so that the library's allocations go through the program's malloc.
  add_executable(no_alloc tests/no_alloc.cpp tests/counting_malloc.c)
  target_link_libraries(no_alloc PRIVATE impmap::impmap_static)
  add_test(NAME no_alloc COMMAND no_alloc "${IMPMAP_REPO_ROOT}")
  # The benchmark is built here and run by hand (see BENCHMARKS.md), not by ctest.
  add_executable(bench_update bench/bench_update.cpp)
  target_link_libraries(bench_update PRIVATE impmap::impmap)
  # A program linking the installed package through the shared library: the C smoke test.
  impmap_test(c_smoke_shared tests/smoke.c)
endif()
