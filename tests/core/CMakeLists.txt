# tests for the core layer: number formatting (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(core_tests LIBS liftopt::core SOURCES text_test.cpp)
