# tests for the optimizer layer (see tests/CMakeLists.txt for liftopt_test)
