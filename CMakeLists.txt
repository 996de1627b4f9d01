# Builds the C++ core (a static library with no Python in it), its gtest binary, and the one
# nanobind module AppelWorkbench._appel that FreeCAD's interpreter imports.
cmake_minimum_required(VERSION 3.18)
project(appel_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(APPEL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(APPEL_PYTHON "Build the Python extension" ON)

# Exact arithmetic must stay exact: no fused contractions or fast-math in the core.
add_compile_options(-Wall -Wextra -ffp-contract=off -fno-fast-math)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
option(APPEL_FUZZ "Build libFuzzer targets (clang only)" OFF)
if(APPEL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
  # clang with UBSan spends over ten minutes on the ray kernel's four-wide templates
  # (raycast_kernel_*.cpp; ASan alone: under two). The fuzzer keeps ASan and coverage there; UBSan
  # still runs over them in `make test-sanitize` (gcc, every C++ test and the Python suite).
  set_source_files_properties(${CMAKE_SOURCE_DIR}/AppelWorkbench/cpp/src/raycast_kernel_sse2.cpp
                              ${CMAKE_SOURCE_DIR}/AppelWorkbench/cpp/src/raycast_kernel_avx2.cpp
                              PROPERTIES COMPILE_OPTIONS "-fno-sanitize=undefined")
endif()
if(APPEL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED)
find_library(GMP_LIBRARY gmp REQUIRED)
find_path(GMP_INCLUDE_DIR gmp.h REQUIRED)

file(GLOB APPEL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/AppelWorkbench/cpp/src/*.cpp)
add_library(appel_core STATIC ${APPEL_CORE_SOURCES})
target_include_directories(appel_core PUBLIC ${CMAKE_SOURCE_DIR}/AppelWorkbench/cpp/include ${GMP_INCLUDE_DIR})
target_link_libraries(appel_core PUBLIC OpenMP::OpenMP_CXX ${GMP_LIBRARY})

if(APPEL_PYTHON)
  find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(nanobind CONFIG REQUIRED)
  nanobind_add_module(_appel NB_STATIC ${CMAKE_SOURCE_DIR}/AppelWorkbench/cpp/bindings/module.cpp)
  target_link_libraries(_appel PRIVATE appel_core)
endif()

enable_testing()
find_package(GTest REQUIRED)
file(GLOB APPEL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cpp/*.cpp)
add_executable(appel_tests ${APPEL_TEST_SOURCES})
target_link_libraries(appel_tests PRIVATE appel_core GTest::gtest GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(appel_tests DISCOVERY_TIMEOUT 60)

# Fuzz targets (clang + libFuzzer), built only when asked:
#   cmake -DAPPEL_FUZZ=ON -DAPPEL_PYTHON=OFF -DCMAKE_CXX_COMPILER=clang++   (make fuzz does this)
# The core itself is instrumented (fuzzer-no-link) so coverage guides the fuzzer into it; ASan and
# UBSan run in the same binaries. Each tests/fuzz/*.cpp is one target; `appel_fuzzers` builds them all.
if(APPEL_FUZZ)
  file(GLOB APPEL_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/*.cpp)
  add_custom_target(appel_fuzzers)
  foreach(src ${APPEL_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests/fuzz)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE appel_core)
    add_dependencies(appel_fuzzers ${name})
  endforeach()
endif()
