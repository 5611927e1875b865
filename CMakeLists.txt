cmake_minimum_required(VERSION 3.18)
# The one version: pyproject.toml reads it from here. The build type is pyproject.toml's
# (every build goes through scikit-build-core: `make`, `pip install`).
project(usrt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# system libraries by their package configs (Debian: libeigen3-dev, libsundials-dev)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# SUNDIALS 6.x and 7.x (sundials_version.hpp holds the names that differ). Its version file
# accepts only its own major version, so the range is checked here.
find_package(SUNDIALS REQUIRED)
if(SUNDIALS_VERSION VERSION_LESS 6 OR NOT SUNDIALS_VERSION VERSION_LESS 8)
  message(FATAL_ERROR "usrt needs SUNDIALS 6.x or 7.x; found ${SUNDIALS_VERSION} in ${SUNDIALS_DIR}")
endif()
# SUNDIALS 6 names its targets <lib>_shared or <lib>_static, 7 also plain <lib>
function(usrt_sundials_target out lib)
  foreach(name ${lib} ${lib}_shared ${lib}_static)
    if(TARGET SUNDIALS::${name})
      set(${out} SUNDIALS::${name} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  set(${out} "" PARENT_SCOPE)
endfunction()
usrt_sundials_target(USRT_IDA ida)
set(USRT_WITH_IDAS OFF)
if(NOT USRT_IDA)
  usrt_sundials_target(USRT_IDA idas)  # IDA with sensitivities: the same forward API
  set(USRT_WITH_IDAS ON)
endif()
usrt_sundials_target(USRT_NVECSERIAL nvecserial)
usrt_sundials_target(USRT_SUNMATRIXDENSE sunmatrixdense)
if(NOT USRT_IDA OR NOT USRT_NVECSERIAL OR NOT USRT_SUNMATRIXDENSE)
  message(FATAL_ERROR "SUNDIALS ${SUNDIALS_VERSION} in ${SUNDIALS_DIR} lacks IDA (or IDAS), nvecserial or sunmatrixdense")
endif()
message(STATUS "usrt: SUNDIALS ${SUNDIALS_VERSION}, ${USRT_IDA}")

add_library(usrt_engine STATIC
  cpp/src/parameters.cpp
  cpp/src/model.cpp
  cpp/src/kinematics.cpp
  cpp/src/forward.cpp
  cpp/src/gravity.cpp
  cpp/src/extension_spring.cpp
  cpp/src/compression_spring.cpp
  cpp/src/joint_stop.cpp
  cpp/src/damping.cpp
  cpp/src/cable_friction.cpp
  cpp/src/cables.cpp
  cpp/src/inertia.cpp
  cpp/src/inertia_derivatives.cpp
  cpp/src/body_wrench.cpp
  cpp/src/taut_sets.cpp
  cpp/src/statics.cpp
  cpp/src/task_kinematics.cpp
  cpp/src/static_curvature.cpp
  cpp/src/task_statics.cpp
  cpp/src/workspace.cpp
  cpp/src/springs.cpp
  cpp/src/spline.cpp
  cpp/src/quintic_spline.cpp
  cpp/src/trajectory.cpp
  cpp/src/base_motion.cpp
  cpp/src/tail_dae.cpp
  cpp/src/floating_body.cpp
  cpp/src/dynamics.cpp
  cpp/src/ida_integrator.cpp
  cpp/src/simulator.cpp
  cpp/src/serial_kernels.cpp
  cpp/src/elastic_plant.cpp
  cpp/src/torque_profile.cpp
  cpp/src/motor_loop.cpp
  cpp/src/sync_window.cpp
  cpp/src/newton_linear_solver.cpp)
target_include_directories(usrt_engine PUBLIC cpp/include)
target_link_libraries(usrt_engine PUBLIC Eigen3::Eigen ${USRT_IDA} ${USRT_NVECSERIAL} ${USRT_SUNMATRIXDENSE})
if(USRT_WITH_IDAS)
  target_compile_definitions(usrt_engine PUBLIC USRT_WITH_IDAS)
endif()
set_target_properties(usrt_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(usrt_engine PRIVATE -Wall -Wextra)

if(SKBUILD)
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE
    cpp/bindings/module.cpp
    cpp/bindings/expose_parameters.cpp
    cpp/bindings/expose_tail.cpp
    cpp/bindings/expose_body.cpp
    cpp/bindings/expose_statics.cpp
    cpp/bindings/expose_task.cpp
    cpp/bindings/expose_springs.cpp
    cpp/bindings/expose_dynamics.cpp
    cpp/bindings/expose_plant.cpp
    cpp/bindings/expose_friction.cpp
    cpp/bindings/expose_motor_loop.cpp
    cpp/bindings/convert.cpp)
  target_link_libraries(_core PRIVATE usrt_engine)
  target_compile_definitions(_core PRIVATE USRT_VERSION="${PROJECT_VERSION}")
  install(TARGETS _core DESTINATION usrt)
endif()

# The C++ tests (target usrt_tests, run by ctest) and benchmarks (target bench_engine) live in
# the same build tree as the Python module; they are built on request, not by `pip install`.
option(USRT_BUILD_TESTS "Define the C++ unit tests (GoogleTest), target usrt_tests" OFF)
option(USRT_BUILD_BENCHMARKS "Define the C++ benchmarks, target bench_engine" OFF)
if(USRT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()
if(USRT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
