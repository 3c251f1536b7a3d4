# tests for the geometry layer (see tests/CMakeLists.txt for liftopt_test)
