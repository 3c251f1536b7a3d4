# tests for the objectives layer (see tests/CMakeLists.txt for liftopt_test)
