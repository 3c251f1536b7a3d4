# app: the liftopt command line. toml++ and CLI11 stay inside these .cpp files.
# The config reader (TOML -> the study's typed settings) is a library of its own: the Python module reads
# configs exactly as the command line does, without the commands, pictures and cairo.
add_library(liftopt_config STATIC config.cpp)
target_link_libraries(liftopt_config PUBLIC liftopt::study PRIVATE tomlplusplus::tomlplusplus)
add_library(liftopt_app STATIC
  cmd_evaluate.cpp
  cmd_grind.cpp
  grinding_plots.cpp
  cmd_sweep.cpp
  cmd_trajectory.cpp
  cmd_optimize.cpp
  canvas.cpp
  plot.cpp
  plot_axes.cpp
  pictures.cpp
  vtk.cpp
  cmd_geometry.cpp
  cmd_calibrate.cpp
  cmd_ask_tell.cpp
)
target_link_libraries(liftopt_app
  PUBLIC liftopt_config liftopt::study
  PRIVATE tomlplusplus::tomlplusplus PkgConfig::CAIRO)

add_executable(liftopt main.cpp)
target_link_libraries(liftopt PRIVATE liftopt_app CLI11::CLI11)
# The executable lands at build/liftopt, as the README says.
set_target_properties(liftopt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
