# tests for the geometry layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(geometry_tests LIBS liftopt::geometry SOURCES
  profiles_test.cpp
  profile_registry_test.cpp
  wall_query_test.cpp
  mesh_test.cpp
  validity_test.cpp
  lifter_rows_test.cpp
  polyline_test.cpp
)
