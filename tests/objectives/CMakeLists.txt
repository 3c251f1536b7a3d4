# tests for the objectives layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(objectives_tests LIBS liftopt::objectives SOURCES trajectory_test.cpp empirical_power_test.cpp)
# Trend tests: short DEM runs of small mills (about a minute in all on 2 cores).
if(TARGET liftopt::dem)
  liftopt_test(objectives_trend_tests LIBS liftopt::objectives liftopt::dem SOURCES trend_test.cpp)
endif()
