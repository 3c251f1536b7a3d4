# app: the liftopt command line. toml++ and CLI11 stay inside these .cpp files.
add_library(liftopt_app STATIC
  config.cpp
)
target_link_libraries(liftopt_app PUBLIC liftopt::geometry PRIVATE tomlplusplus::tomlplusplus)

add_executable(liftopt main.cpp)
target_link_libraries(liftopt PRIVATE liftopt_app CLI11::CLI11 nlohmann_json::nlohmann_json)
