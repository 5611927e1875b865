cmake_minimum_required(VERSION 3.18)
if(NOT SKBUILD_PROJECT_VERSION)
  set(SKBUILD_PROJECT_VERSION 0.1.0)  # plain CMake builds (C++ tests, benchmarks)
endif()
project(usrt VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# system libraries from Debian packages (libeigen3-dev, libsundials-dev), by their package configs
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED COMPONENTS ida nvecserial sunmatrixdense)

add_library(usrt_engine STATIC
  cpp/src/parameters.cpp
  cpp/src/model.cpp
  cpp/src/kinematics.cpp
  cpp/src/cables.cpp
  cpp/src/loads.cpp
  cpp/src/inertia.cpp
  cpp/src/inertia_derivatives.cpp
  cpp/src/joint_equations.cpp
  cpp/src/statics.cpp
  cpp/src/springs.cpp
  cpp/src/spline.cpp
  cpp/src/trajectory.cpp
  cpp/src/dynamics.cpp
  cpp/src/integrator.cpp
  cpp/src/ida_handles.cpp
  cpp/src/serial_kernels.cpp
  cpp/src/elastic_plant.cpp
  cpp/src/newton_linear_solver.cpp)
target_include_directories(usrt_engine PUBLIC cpp/include)
# SUNDIALS 6 names its targets <lib>_shared; later releases also plain <lib>
set(USRT_SUNDIALS_TARGETS)
foreach(lib ida nvecserial sunmatrixdense)
  if(TARGET SUNDIALS::${lib})
    list(APPEND USRT_SUNDIALS_TARGETS SUNDIALS::${lib})
  else()
    list(APPEND USRT_SUNDIALS_TARGETS SUNDIALS::${lib}_shared)
  endif()
endforeach()
target_link_libraries(usrt_engine PUBLIC Eigen3::Eigen ${USRT_SUNDIALS_TARGETS})
set_target_properties(usrt_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(usrt_engine PRIVATE -Wall -Wextra)

if(SKBUILD)
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE
    cpp/bindings/module.cpp
    cpp/bindings/expose_parameters.cpp
    cpp/bindings/expose_tail.cpp
    cpp/bindings/expose_statics.cpp
    cpp/bindings/expose_springs.cpp
    cpp/bindings/expose_dynamics.cpp
    cpp/bindings/expose_plant.cpp
    cpp/bindings/convert.cpp)
  target_link_libraries(_core PRIVATE usrt_engine)
  target_compile_definitions(_core PRIVATE USRT_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core DESTINATION usrt)
endif()

option(USRT_BUILD_TESTS "Build the C++ unit tests (GoogleTest, run by ctest)" OFF)
option(USRT_BUILD_BENCHMARKS "Build the C++ benchmarks" OFF)
if(USRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()
if(USRT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
