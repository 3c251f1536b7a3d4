cmake_minimum_required(VERSION 3.25)
project(liftopt VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # CGAL warns (and everything is slow) without an optimised build.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LIFTOPT_WERROR "Treat compiler warnings as errors" OFF)
include(CTest)


# Every dependency is a Debian package (see setup.sh); nothing is downloaded at build time.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(CGAL REQUIRED)
find_package(SUNDIALS REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(DXFLIB REQUIRED IMPORTED_TARGET dxflib)  # libdxflib-dev: reads drawn lifter sections (DXF)
find_package(Threads REQUIRED)
# Optional: the MPI executor (`mpirun -n K liftopt optimize ... --executor mpi`); without it the build refuses
# --executor mpi with a clear message.
find_package(MPI COMPONENTS C)
option(LIFTOPT_WITH_MPI "Build the MPI executor (needs MPI, e.g. Debian's libopenmpi-dev)" ${MPI_C_FOUND})
if(LIFTOPT_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "LIFTOPT_WITH_MPI=ON but CMake found no MPI (install libopenmpi-dev, or configure with -DLIFTOPT_WITH_MPI=OFF)")
endif()
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(EXPAT REQUIRED)  # test-only: the VTK output is read back with a real XML parser
  include(GoogleTest)
endif()
find_package(benchmark QUIET)

# The Python module (python/): Debian's pybind11-dev and python3-dev; without them liftopt builds as before.
# pybind11 is built against Debian's interpreter, so that one is looked for first: on a machine where `python3`
# on PATH is another interpreter (pyenv, conda), a module built for it would not import in /usr/bin/python3 nor
# see Debian's packages. -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the liftopt module is built for")
endif()
find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)  # finds Python3 above (FindPython mode), not its own search
endif()
set(liftopt_python_default OFF)
if(Python3_FOUND AND pybind11_FOUND)
  set(liftopt_python_default ON)
endif()
option(LIFTOPT_WITH_PYTHON "Build the Python module liftopt (needs pybind11 and Python 3 headers)" ${liftopt_python_default})
if(LIFTOPT_WITH_PYTHON AND NOT (Python3_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "LIFTOPT_WITH_PYTHON is ON but pybind11 or the Python 3 headers were not found "
                      "(Debian: apt-get install pybind11-dev python3-dev; or -DLIFTOPT_WITH_PYTHON=OFF)")
endif()

add_library(liftopt_warnings INTERFACE)
# -Wno-restrict: GCC 12 false positive in std::string (GCC bug 105329) at -O3.
target_compile_options(liftopt_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter -Wno-restrict
                       $<$<BOOL:${LIFTOPT_WERROR}>:-Werror>)

# The git commit of the tree being built, refreshed at every build (see cmake/build_info.cmake).
set(LIFTOPT_BUILD_INFO ${CMAKE_BINARY_DIR}/generated/liftopt_build_info.hpp)
add_custom_target(liftopt_build_info ALL
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${LIFTOPT_BUILD_INFO} -P ${PROJECT_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${LIFTOPT_BUILD_INFO}
  COMMENT "liftopt: git commit of the tree"
  VERBATIM)

add_subdirectory(core)
target_include_directories(liftopt_core PUBLIC ${CMAKE_BINARY_DIR}/generated)
add_subdirectory(geometry)
add_subdirectory(dem)
add_subdirectory(objectives)
add_subdirectory(optimizer)
add_subdirectory(study)
add_subdirectory(app)
if(LIFTOPT_WITH_PYTHON)
  add_subdirectory(python)
endif()
add_dependencies(liftopt_optimizer liftopt_build_info)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
