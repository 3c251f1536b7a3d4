# tests for the objectives layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(objectives_tests LIBS liftopt::objectives SOURCES trajectory_test.cpp empirical_power_test.cpp)
