cmake_minimum_required(VERSION 3.18)
project(simready VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(SIMREADY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SIMREADY_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SIMREADY_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SIMREADY_FUZZ "Build libFuzzer targets (needs clang++)" OFF)

if(SIMREADY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SIMREADY_FUZZ)
  # Coverage instrumentation for the library too, so libFuzzer sees inside the readers.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(TBB REQUIRED)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
find_library(TETGEN_LIBRARY NAMES tet REQUIRED)
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
# SuiteSparse CHOLMOD: the supernodal Cholesky factorization of the FEM's implicit step.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY NAMES cholmod REQUIRED)
# stb (Debian libstb-dev): PNG/JPEG decoding of textures and PNG encoding of the visual report.
find_path(STB_INCLUDE_DIR stb/stb_image.h REQUIRED)
find_library(STB_LIBRARY NAMES stb REQUIRED)

# The real models used by tests and benchmarks: one setting, overridable by the environment.
set(SIMREADY_DEFAULT_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data")

file(GLOB_RECURSE SIMREADY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/simready/*.cpp)
add_library(simready_lib STATIC ${SIMREADY_SOURCES})
set_target_properties(simready_lib PROPERTIES OUTPUT_NAME simready)
target_include_directories(simready_lib PUBLIC ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(simready_lib PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt TBB::tbb
                                      PRIVATE CGAL::CGAL TinyGLTF::TinyGLTF OpenVDB::openvdb ${TETGEN_LIBRARY} ${CHOLMOD_LIBRARY} ${STB_LIBRARY})
target_include_directories(simready_lib PRIVATE ${TETGEN_INCLUDE_DIR} ${CHOLMOD_INCLUDE_DIR} ${STB_INCLUDE_DIR})
target_compile_definitions(simready_lib PUBLIC SIMREADY_VERSION="${PROJECT_VERSION}")
# CGAL lives in few translation units; the rest must not pay its compile time.
add_library(simready ALIAS simready_lib)

add_executable(simready_cli apps/simready_main.cpp)
set_target_properties(simready_cli PROPERTIES OUTPUT_NAME simready RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(simready_cli PRIVATE simready_lib)
target_link_libraries(simready_cli PRIVATE CLI11::CLI11)

if(SIMREADY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB SIMREADY_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(simready_tests ${SIMREADY_TEST_SOURCES})
  target_link_libraries(simready_tests PRIVATE simready_lib GTest::gtest GTest::gtest_main)
  target_compile_definitions(simready_tests PRIVATE
    SIMREADY_DEFAULT_DATA_DIR="${SIMREADY_DEFAULT_DATA_DIR}"
    SIMREADY_CLI_PATH="$<TARGET_FILE:simready_cli>"
    SIMREADY_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
  add_dependencies(simready_tests simready_cli)
  include(GoogleTest)
  gtest_discover_tests(simready_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

if(SIMREADY_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB SIMREADY_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${SIMREADY_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE simready_lib benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE SIMREADY_DEFAULT_DATA_DIR="${SIMREADY_DEFAULT_DATA_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  endforeach()
  # The CGAL peer baseline (alpha wrap + isotropic remeshing) uses CGAL directly.
  target_link_libraries(peer_cgal_alpha_wrap PRIVATE CGAL::CGAL)
endif()

if(SIMREADY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SIMREADY_FUZZ needs clang++ (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_executable(fuzz_obj fuzz/fuzz_obj.cpp)
  target_link_options(fuzz_obj PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_obj PRIVATE simready_lib)
  set_target_properties(fuzz_obj PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endif()
