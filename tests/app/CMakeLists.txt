# tests for the app layer (see tests/CMakeLists.txt for liftopt_test)
