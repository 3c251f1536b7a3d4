# The Python module against the command line it mirrors (test_module.py, plain unittest), run with the
# interpreter the module was built for (Debian's /usr/bin/python3) and the build tree on PYTHONPATH.
# Python.Module: geometry, archives, errors (no DEM time; label fast). Python.Evaluate: short DEM runs beside
# the same runs of the CLI (label dem). Python.Search: ask/tell on an archive the CLI shares (label fast).
set(script ${CMAKE_CURRENT_SOURCE_DIR}/test_module.py)
if(TARGET liftopt_python)
  foreach(part Module Evaluate Search)
    add_test(NAME Python.${part} COMMAND ${Python3_EXECUTABLE} ${script} -v ${part})
    set_tests_properties(Python.${part} PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:liftopt_python>;LIFTOPT_BINARY=$<TARGET_FILE:liftopt>;LIFTOPT_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  set_tests_properties(Python.Module Python.Search PROPERTIES LABELS fast)
  set_tests_properties(Python.Evaluate PROPERTIES LABELS dem)
else()
  # Not built (no pybind11-dev / python3-dev, or -DLIFTOPT_WITH_PYTHON=OFF): reported as skipped, with the reason.
  foreach(part Module Evaluate Search)
    add_test(NAME Python.${part} COMMAND sh -c "echo 'skipped: the Python module was not built (LIFTOPT_WITH_PYTHON is OFF: install pybind11-dev and python3-dev, or configure with -DLIFTOPT_WITH_PYTHON=ON)'; exit 77")
    set_tests_properties(Python.${part} PROPERTIES SKIP_RETURN_CODE 77 LABELS fast)
  endforeach()
endif()
