# tests for the app layer: config reading and the command line (see tests/CMakeLists.txt for liftopt_test)
# SLOW: the tests that run DEM time through the command line (a calibration fit, a resumed calibration, an
# evaluation with pictures, a one-design search, sweeps, the shipped configs' short runs, an evaluation's
# progress lines) and the ZDT1 example through a Python command (40 forked evaluations); the rest check input and output in milliseconds.
liftopt_test(app_tests LIBS liftopt_app
  SOURCES config_test.cpp keys_test.cpp archive_rows_test.cpp interactions_test.cpp charge_test.cpp identity_test.cpp cli_test.cpp calibration_test.cpp sweep_test.cpp progress_test.cpp shipped_configs_test.cpp
          design_request_test.cpp
          lifter_rows_test.cpp polyline_cli_test.cpp adaptive_test.cpp grinding_cli_test.cpp external_evaluator_test.cpp ask_tell_cli_test.cpp
          fidelity_cli_test.cpp front_table_test.cpp report_stderr_test.cpp
  SLOW Calibrate.* Mpi.* AskTellCli.OptimizeResume* Cli.CalibrateResumes* Cli.CalibrateOfOneRevolution* Cli.EvaluateOfOneRevolution* Cli.EvaluateRegimeLine* PicturesCli.Evaluate* ArchiveCli.StoredSeed* Sweep.* Progress.Evaluate* LifterRowsRun.* AdaptiveLength.ATight* AdaptiveLength.ItsStandard* AdaptiveLength.SpinUp*
       Configs/ShippedConfig.EvaluateShortRun/* Configs/ShippedConfig.SweepShortRun/*
       Configs/ShippedConfig.OptimizeAndParetoShortRun/* PolylineCli.Evaluate* GrindCli.FromAStoredRun* GrindCli.TheClassTable*
       ExternalEvaluator.Zdt1Example* FidelityCli.MultiFidelityOptimize* ReportStderr.*
  CLI Commands/*)
target_compile_definitions(app_tests PRIVATE LIFTOPT_BINARY="$<TARGET_FILE:liftopt>")
add_dependencies(app_tests liftopt)
# pictures and ParaView files, read back with cairo and with a real XML parser (expat, test-only)
target_sources(app_tests PRIVATE pictures_test.cpp plot_axes_test.cpp)
target_link_libraries(app_tests PRIVATE PkgConfig::CAIRO EXPAT::EXPAT)
# the archive, one writer at a time, damaged and foreign files (the tests damage archives with SQLite itself)
target_sources(app_tests PRIVATE archive_cli_test.cpp)
target_link_libraries(app_tests PRIVATE SQLite::SQLite3)
# every output option of every command, pointed where it cannot write: exit 2 before any DEM time, nothing written
target_sources(app_tests PRIVATE output_paths_test.cpp)
# --executor mpi through mpirun (3 ranks on this host; labelled dem), or its refusal in a build without MPI
target_sources(app_tests PRIVATE mpi_test.cpp)
if(LIFTOPT_WITH_MPI)
  target_compile_definitions(app_tests PRIVATE LIFTOPT_WITH_MPI=1)
endif()
