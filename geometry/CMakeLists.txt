# geometry: profiles, layouts, validity, wall distance queries, STL export. CGAL stays inside validity.cpp.
add_library(liftopt_geometry
  outline.cpp
  profile_registry.cpp
  profiles/common.cpp
  profiles/rectangular.cpp
  profiles/trapezoidal.cpp
  profiles/triangular.cpp
  profiles/ladder.cpp
  profiles/semicircle.cpp
  profiles/tilted_roof.cpp
  profiles/polyline.cpp
  exposed.cpp
  wall_query.cpp
  properties.cpp
  mesh.cpp
  validity.cpp
)
add_library(liftopt::geometry ALIAS liftopt_geometry)
target_link_libraries(liftopt_geometry PUBLIC liftopt::core PRIVATE CGAL::CGAL)
target_compile_options(liftopt_geometry PRIVATE -fno-math-errno)  # lets sqrt inline; nothing here reads errno
