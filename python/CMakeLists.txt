# python: the module `liftopt` for notebooks, a thin pybind11 layer over study/ and optimizer/ (and the config
# reader app/config.cpp, so a config reads exactly as on the command line). The module lands in build/python:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import liftopt; print(liftopt.version())"
# NO_EXTRAS: no link-time optimisation of the module (it would only slow the 2-core build; the time is spent in
# the static libraries).
pybind11_add_module(liftopt_python MODULE NO_EXTRAS
  module.cpp
  convert.cpp
  errors.cpp
  mill.cpp
  archive.cpp
  search.cpp
)
set_target_properties(liftopt_python PROPERTIES OUTPUT_NAME liftopt LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(liftopt_python PRIVATE liftopt_config liftopt::study liftopt_warnings)

# `cmake --install build` puts it where Debian's /usr/bin/python3 looks for site packages under the prefix
# (/usr/local/lib/python3.11/dist-packages for the default prefix /usr/local).
set(LIFTOPT_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python module, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS liftopt_python LIBRARY DESTINATION ${LIFTOPT_PYTHON_INSTALL_DIR} COMPONENT python)
