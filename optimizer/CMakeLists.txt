# optimizer: design space, Gaussian processes, acquisition, Pareto, archive. Knows nothing of mills.
add_library(liftopt_optimizer
  acquisition.cpp
  ask_tell.cpp
  archive.cpp
  cokriging.cpp
  design_space.cpp
  executor.cpp
  gaussian_process.cpp
  pareto.cpp
  result_document.cpp
  command_evaluator.cpp
  regression.cpp
  local_minimise.cpp
  multifidelity_acquisition.cpp
  multifidelity_problems.cpp
  nlopt_minimise.cpp
  search.cpp
  test_problems.cpp)
add_library(liftopt::optimizer ALIAS liftopt_optimizer)
target_link_libraries(liftopt_optimizer
  PUBLIC liftopt::core Eigen3::Eigen
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE NLopt::nlopt SQLite::SQLite3 Threads::Threads liftopt_warnings)
# The MPI executor when MPI was found (LIFTOPT_WITH_MPI); otherwise the same API, which refuses --executor mpi.
if(LIFTOPT_WITH_MPI)
  target_sources(liftopt_optimizer PRIVATE mpi_executor.cpp)
  target_link_libraries(liftopt_optimizer PRIVATE MPI::MPI_C)
else()
  target_sources(liftopt_optimizer PRIVATE mpi_unavailable.cpp)
endif()
