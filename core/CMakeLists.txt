# The vocabulary shared by every layer: errors, units, the frame convention, number and text formatting, and
# output files written whole or not at all.
add_library(liftopt_core STATIC text.cpp files.cpp)
add_library(liftopt::core ALIAS liftopt_core)
target_include_directories(liftopt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(liftopt_core PUBLIC Eigen3::Eigen liftopt_warnings)
target_compile_definitions(liftopt_core PUBLIC LIFTOPT_VERSION="${PROJECT_VERSION}")
