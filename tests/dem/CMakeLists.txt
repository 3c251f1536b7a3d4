# tests for the dem layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(dem_tests LIBS liftopt::dem SOURCES
  test_impact.cpp
)
