# tests for the app layer: config reading and the command line (see tests/CMakeLists.txt for liftopt_test)
if(TARGET liftopt_app)
  liftopt_test(app_tests LIBS liftopt_app SOURCES config_test.cpp)
endif()
