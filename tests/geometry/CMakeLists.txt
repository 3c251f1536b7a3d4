# tests for the geometry layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(geometry_tests LIBS liftopt::geometry SOURCES
  test_profiles.cpp
  test_profile_registry.cpp
  test_wall_query.cpp
  test_mesh.cpp
  test_validity.cpp
)
