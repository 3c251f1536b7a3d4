# tests for the dem layer (see tests/CMakeLists.txt for liftopt_test)
