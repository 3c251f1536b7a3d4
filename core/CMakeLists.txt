# Header-only vocabulary shared by every layer: errors, units, the frame convention.
add_library(liftopt_core INTERFACE)
add_library(liftopt::core ALIAS liftopt_core)
target_include_directories(liftopt_core INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(liftopt_core INTERFACE Eigen3::Eigen liftopt_warnings)
target_compile_definitions(liftopt_core INTERFACE LIFTOPT_VERSION="${PROJECT_VERSION}")
