# One test executable per layer folder (tests/<layer>/, one file per subject, named <subject>_test.cpp). Physics
# tests state their numbers in comments.
#
# Labels: `ctest -L fast` runs the unit tests (a few seconds on 2 cores); `ctest -L dem` runs the tests that
# simulate a mill or a box for a second or more (physics, trends, golden, the CLI runs that simulate); plain
# `ctest` runs them all. A test gets `dem` when its executable is LABEL dem, or when its name matches one of the
# gtest filter patterns given as SLOW (e.g. `Calibrate.*`); `cli` when it matches one given as CLI (the sweep of
# every command's output options, about a hundred short runs of the binary, 2-3 s); every other test is `fast`.
function(liftopt_test name)
  cmake_parse_arguments(T "" "LABEL" "LIBS;SOURCES;SLOW;CLI" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL fast)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main liftopt_warnings)
  target_compile_definitions(${name} PRIVATE TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                             LIFTOPT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(T_SLOW OR T_CLI)
    set(excluded ${T_SLOW} ${T_CLI})
    list(JOIN excluded ":" other_filter)
    if(T_SLOW)
      list(JOIN T_SLOW ":" slow_filter)
      gtest_discover_tests(${name} TEST_FILTER "${slow_filter}" TEST_LIST ${name}_SLOW_TESTS
                           DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS dem)
    endif()
    if(T_CLI)
      list(JOIN T_CLI ":" cli_filter)
      gtest_discover_tests(${name} TEST_FILTER "${cli_filter}" TEST_LIST ${name}_CLI_TESTS
                           DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS cli)
    endif()
    gtest_discover_tests(${name} TEST_FILTER "-${other_filter}" TEST_LIST ${name}_OTHER_TESTS
                         DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${T_LABEL})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${T_LABEL})
  endif()
endfunction()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(dem)
add_subdirectory(objectives)
add_subdirectory(optimizer)
add_subdirectory(app)
add_subdirectory(fuzz)
add_subdirectory(python)
