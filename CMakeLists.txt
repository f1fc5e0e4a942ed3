cmake_minimum_required(VERSION 3.18)
project(popup_book VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(POPUP_BUILD_TESTS "Build the C++ unit tests" ON)
option(POPUP_BUILD_PYTHON "Build the Python module for Blender" ON)
option(POPUP_CUDA "Evaluate the search on an NVIDIA GPU as well (needs the CUDA toolkit)" OFF)

if(POPUP_CUDA)
  include(CheckLanguage)
  check_language(CUDA)
  if(NOT CMAKE_CUDA_COMPILER)
    message(FATAL_ERROR "POPUP_CUDA=ON needs the CUDA compiler (nvcc), and CMake found none. "
      "Install the CUDA toolkit and put nvcc on PATH (or pass -DCMAKE_CUDA_COMPILER=/path/to/nvcc), "
      "or configure with -DPOPUP_CUDA=OFF for the CPU-only build.")
  endif()
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    set(CMAKE_CUDA_ARCHITECTURES 90)  # Hopper (H100); override for other cards
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
  message(STATUS "popup-book: GPU evaluation on, CUDA ${CUDAToolkit_VERSION}, architectures ${CMAKE_CUDA_ARCHITECTURES}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs shape)
find_package(nlohmann_json 3 REQUIRED)
find_package(CGAL 5 REQUIRED)
# cairo draws the blueprint's PDF (scripts/install-deps.sh installs libcairo2-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Clipper offsets polygons for refinement's craft limits (libpolyclipping-dev).
pkg_check_modules(CLIPPER REQUIRED IMPORTED_TARGET polyclipping)

# Our own code compiles without warnings; third-party headers are SYSTEM.
set(POPUP_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# native/src is grouped by domain: model, search, fabrication, io, pipeline.
file(GLOB POPUP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/src/*/*.cpp)
add_library(popup_core STATIC ${POPUP_SOURCES})
target_include_directories(popup_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/native/include)
# native/src holds the headers no front end includes (search/worker_pool.h, model/exact_polygons.h):
# for the library itself, its GPU code and the tests only.
target_include_directories(popup_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native/src)
target_include_directories(popup_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(popup_core PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json PRIVATE CGAL::CGAL PkgConfig::CAIRO PkgConfig::CLIPPER)
target_compile_options(popup_core PRIVATE "$<$<COMPILE_LANGUAGE:CXX>:${POPUP_WARNINGS}>")
if(POPUP_CUDA)
  target_sources(popup_core PRIVATE native/cuda/gpu_evaluation.cpp native/cuda/kernels.cu)
  target_compile_definitions(popup_core PRIVATE POPUP_WITH_CUDA)
  # No fused multiply-adds: the kernels round as the CPU code they stand for.
  target_compile_options(popup_core PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
  # The static runtime: the programs need only the driver's libcuda.
  target_link_libraries(popup_core PUBLIC CUDA::cudart_static)
endif()

add_executable(popup-book native/cli/main.cpp)
target_link_libraries(popup-book PRIVATE popup_core)
target_compile_options(popup-book PRIVATE ${POPUP_WARNINGS})
set_target_properties(popup-book PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(POPUP_CUDA)
  # GPU against CPU on one machine; reads pictures decoded already, so it
  # needs no image codecs where it runs.
  add_executable(popup-gpu-bench native/cuda/bench.cpp)
  target_link_libraries(popup-gpu-bench PRIVATE popup_core)
  target_include_directories(popup-gpu-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native/src)
  target_link_options(popup-gpu-bench PRIVATE -Wl,--as-needed)
  target_compile_options(popup-gpu-bench PRIVATE ${POPUP_WARNINGS})
  set_target_properties(popup-gpu-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()

if(POPUP_BUILD_PYTHON)
  # The module must match the interpreter Blender runs (see scripts/blender-python).
  if(NOT POPUP_PYTHON)
    set(POPUP_PYTHON /usr/bin/python3)
  endif()
  set(Python_EXECUTABLE ${POPUP_PYTHON})
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_popup_native NO_EXTRAS native/python/module.cpp)
  target_link_libraries(_popup_native PRIVATE popup_core)
  # Put it where the add-on imports it from.
  set_target_properties(_popup_native PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/addon/popup_book)
endif()

if(POPUP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  file(GLOB POPUP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/native/*.cpp)
  add_executable(popup_tests ${POPUP_TEST_SOURCES})
  # opencv_shape only for a test that compares our shape context with OpenCV's.
  target_link_libraries(popup_tests PRIVATE popup_core opencv_shape GTest::gtest GTest::gtest_main)
  target_compile_options(popup_tests PRIVATE ${POPUP_WARNINGS})
  # native/cuda: the GPU-against-CPU comparison (plain C++) its test shares with popup-gpu-bench.
  target_include_directories(popup_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native/cuda ${CMAKE_CURRENT_SOURCE_DIR}/native/src)
  target_compile_definitions(popup_tests PRIVATE
    POPUP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  include(GoogleTest)
  gtest_discover_tests(popup_tests DISCOVERY_TIMEOUT 60)
  # The command line, forked per command line: the fuzz test's runner.
  add_executable(popup-book-forks tests/tools/cli_forks.cpp native/cli/main.cpp)
  target_compile_definitions(popup-book-forks PRIVATE POPUP_CLI_WITHOUT_MAIN)
  target_link_libraries(popup-book-forks PRIVATE popup_core)
  set_target_properties(popup-book-forks PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
