find_package(GTest REQUIRED)
include(GoogleTest)

# one executable per engine stage, registered with ctest test by test
function(usrt_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE usrt_engine GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30)
endfunction()

usrt_add_test(test_parameters)
usrt_add_test(test_kinematics)
usrt_add_test(test_loads)
usrt_add_test(test_inertia)
usrt_add_test(test_statics)
usrt_add_test(test_dynamics)
usrt_add_test(test_elastic_plant)
usrt_add_test(test_serial_kernels)
