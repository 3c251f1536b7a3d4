# tests for the objectives layer (see tests/CMakeLists.txt for liftopt_test)
liftopt_test(objectives_tests LIBS liftopt::objectives SOURCES trajectory_test.cpp empirical_power_test.cpp objective_table_test.cpp grinding_test.cpp)
# Toe and shoulder of the bed on synthetic snapshots (no DEM run; fast).
liftopt_test(objectives_bed_tests LIBS liftopt::objectives liftopt::dem SOURCES bed_test.cpp impact_rate_test.cpp)
# Trend tests: short DEM runs of small mills (about a minute in all on 2 cores).
liftopt_test(objectives_trend_tests LABEL dem LIBS liftopt::objectives liftopt::dem SOURCES trend_test.cpp)
# Golden regression test on a small fixed-seed mill (tests/data/golden_small_mill.json; regenerate with
# LIFTOPT_REGENERATE_GOLDEN=1 ctest --test-dir build -R Golden).
liftopt_test(objectives_golden_tests LABEL dem LIBS liftopt::objectives liftopt::dem nlohmann_json::nlohmann_json
  SOURCES golden_test.cpp)
# The trajectory command on every shipped config (runs the liftopt executable, like tests/app/cli_test.cpp).
liftopt_test(objectives_cli_tests SOURCES trajectory_cli_test.cpp)
target_compile_definitions(objectives_cli_tests PRIVATE LIFTOPT_BINARY="$<TARGET_FILE:liftopt>")
target_include_directories(objectives_cli_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/app)
add_dependencies(objectives_cli_tests liftopt)
# Collision records by material pair: a short run of a small two-material mill on 1 and 2 threads.
liftopt_test(objectives_collision_pairs_tests LABEL dem LIBS liftopt::objectives liftopt::dem SOURCES collision_pairs_test.cpp)
# The grinding model on short DEM runs of the small mill at three speeds (about 20 s).
liftopt_test(objectives_grinding_trend_tests LABEL dem LIBS liftopt::objectives liftopt::dem SOURCES grinding_trend_test.cpp)
