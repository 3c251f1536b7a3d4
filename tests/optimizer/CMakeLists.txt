# tests for the optimizer layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(test_optimizer
  LIBS liftopt::optimizer
  SOURCES test_pareto.cpp test_gaussian_process.cpp test_acquisition.cpp test_design_space.cpp test_search.cpp test_regression.cpp test_local_minimise.cpp test_nlopt_minimise.cpp test_executor.cpp)
