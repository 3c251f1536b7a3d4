# optimizer: design space, Gaussian processes, acquisition, Pareto, archive. Knows nothing of mills.
add_library(liftopt_optimizer
  acquisition.cpp
  ask_tell.cpp
  archive.cpp
  design_space.cpp
  executor.cpp
  gaussian_process.cpp
  pareto.cpp
  result_document.cpp
  regression.cpp
  local_minimise.cpp
  nlopt_minimise.cpp
  search.cpp
  test_problems.cpp)
add_library(liftopt::optimizer ALIAS liftopt_optimizer)
target_link_libraries(liftopt_optimizer
  PUBLIC liftopt::core Eigen3::Eigen
  PRIVATE NLopt::nlopt SQLite::SQLite3 Threads::Threads nlohmann_json::nlohmann_json liftopt_warnings)
