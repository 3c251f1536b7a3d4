// liftopt: finds the best lifter design for a tumbling ball mill. This file only parses the command line.
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <thread>

#include "app/commands.hpp"
#include "core/error.hpp"
#include "optimizer/archive.hpp"
#include "optimizer/mpi_executor.hpp"

namespace {

/// This process's rank as mpirun (Open MPI, or a PMI/PMIx launcher such as srun) tells it before MPI starts; 0
/// outside a launcher. Errors met before (or without) an MPI session are then printed by rank 0 alone, as every
/// rank meets the same ones.
int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"})
    if (const char* v = std::getenv(name); v && *v) return std::atoi(v);
  return 0;
}

/// A rank other than 0 that stops on an error before any MPI session waits a moment first: under mpirun a rank's
/// non-zero exit aborts the job, and rank 0 (the one that prints) could be killed before its message is out.
int leave_after_rank_0(int rank, int status) {
  if (rank > 0) std::this_thread::sleep_for(std::chrono::seconds(2));
  return status;
}

/// Exit statuses: 0 ok, 2 input the user can fix, 3 a run that went numerically wrong, 4 an internal error.
constexpr int exit_input_error = 2;
constexpr int exit_run_error = 3;
constexpr int exit_internal_error = 4;

void add_set_option(CLI::App* cmd, std::vector<std::string>& overrides) {
  cmd->add_option("--set", overrides, "override a config key, e.g. --set lifters.count=8 (repeatable)")
      ->type_name("KEY=VALUE")
      ->allow_extra_args(false);
}

/// `ranks`: what the ranks of an MPI run of this command do ("rank 0 searches, ranks 1..K-1 evaluate").
void add_executor_option(CLI::App* cmd, std::string& executor, const std::string& ranks) {
  cmd->add_option("--executor", executor, "processes (forked workers, --jobs at once; default) or mpi (under `mpirun -n K`: " + ranks + ")")
      ->check(CLI::IsMember({"processes", "mpi"}));
}

/// A seed: decimal digits only, 0 .. 2^64-1 (a bare unsigned conversion would wrap "-5" to 2^64-5).
const CLI::Validator seed_check(
    [](std::string& s) -> std::string {
      const bool digits = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
      errno = 0;
      if (digits) (void)std::strtoull(s.c_str(), nullptr, 10);
      if (!digits || errno == ERANGE) return "a seed is a whole number from 0 to 18446744073709551615 (got " + s + ")";
      return "";
    },
    "UINT64");

/// CLI11's own PositiveNumber / NonNegativeNumber print their range as 0 to 1.8e308 written out in full (over 300
/// digits); these say what is allowed in words.
CLI::Validator number_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& s) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(s.c_str(), &end);
        const bool number = !s.empty() && end && *end == '\0' && errno != ERANGE && std::isfinite(v);
        if (!number || (zero_allowed ? v < 0 : v <= 0))
          return std::string("must be a number ") + (zero_allowed ? ">= 0" : "> 0") + " (got " + s + ")";
        return "";
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}
const CLI::Validator positive = number_check(false);
const CLI::Validator non_negative = number_check(true);

}  // namespace

int main(int argc, char** argv) {
  using namespace liftopt;
  CLI::App app{"liftopt: finds the best lifter design for a tumbling ball mill (DEM + Bayesian optimization)"};
  // the version and the git commit of the build (results move between commits, so the commit is part of it)
  app.set_version_flag("--version", "liftopt " + optimizer::liftopt_version() + " (commit " + optimizer::liftopt_commit() +
                                        (optimizer::liftopt_modified() ? ", modified" : "") + ")");
  app.require_subcommand(1);

  app::GeometryOptions geo;
  CLI::App* geometry = app.add_subcommand("geometry", "check a lifter layout, print its areas, masses and angles, export STL");
  geometry->add_option("config", geo.config, "mill configuration (TOML)")->required();
  add_set_option(geometry, geo.overrides);
  geometry->add_option("--stl", geo.stl_path, "write shell + lifters + lids as a watertight STL (metres)");
  geometry->add_flag("!--binary", geo.stl_ascii, "write binary STL instead of ASCII");
  geometry->add_option("--chord-tolerance", geo.chord_tolerance_m, "largest distance of the STL facets from the true surface [m]")
      ->check(positive);
  geometry->add_option("--picture", geo.picture_path, "draw the dimensioned lifter layout, .png or .svg");

  app::EvaluateOptions ev;
  CLI::App* evaluate = app.add_subcommand("evaluate", "simulate one design with the DEM and print its objectives");
  evaluate->add_option("config", ev.config, "mill configuration (TOML)")->required();
  add_set_option(evaluate, ev.overrides);
  evaluate->add_option("--design", ev.design_file, "file of `section.key = value` design overrides (applied before --set)");
  evaluate->add_option("--json", ev.json_path, "write the figures as JSON under fixed keys");
  evaluate->add_option("--csv", ev.csv_path, "write the time series (time, torque, power, kinetic energy, contacts)");
  CLI::Option* quiet = evaluate->add_flag("--quiet", ev.quiet, "no progress on stderr");
  evaluate->add_flag("--progress", ev.progress, "progress as one plain line per interval even on a terminal (off a terminal it always is)")
      ->excludes(quiet);
  evaluate->add_option("--progress-interval", ev.progress_interval_s, "seconds between plain progress lines (default 5)")
      ->check(CLI::Range(0.01, 3600.0));
  evaluate->add_option("--snapshot", ev.snapshot_path, "end view of the charge coloured by speed at the end of the run, .png or .svg");
  evaluate->add_option("--snapshots", ev.snapshots, "frames evenly spaced over the last revolution, for --snapshot (FILE-000.png ...) and --vtk")
      ->check(CLI::Range(1, 360));
  evaluate->add_option("--plots", ev.plots_dir, "folder for power_energy.png (against time) and collision_spectrum.png");
  evaluate->add_option("--vtk", ev.vtk_dir, "folder for ParaView files: particles_NNN.vtp, mill_NNN.vtp, liftopt.pvd");

  app::GrindOptions gd;
  CLI::App* grind = app.add_subcommand("grind", "batch grind of the config's [ore] with breakage rates from the DEM's collision spectra");
  grind->add_option("config", gd.config, "mill configuration (TOML)")->required();
  add_set_option(grind, gd.overrides);
  grind->add_option("--from", gd.from_json, "an evaluation JSON (evaluate --json) whose spectra are used instead of a new DEM run");
  grind->add_option("--json", gd.json_path, "write the grinding figures as JSON");
  grind->add_option("--plots", gd.plots_dir, "folder for grinding_passing.png (passing against size over time) and breakage_rates.png (S against size)");
  grind->add_flag("--quiet", gd.quiet, "no progress on stderr (a DEM run without --from)");

  app::SweepOptions sw;
  CLI::App* sweep = app.add_subcommand("sweep", "full-factorial runs over config keys, tabulated like seed 000 Figure 4");
  sweep->add_option("config", sw.config, "mill configuration (TOML)")->required();
  add_set_option(sweep, sw.overrides);
  sweep->add_option("--grid", sw.grids, "a swept key and its values, e.g. --grid lifters.count=4,6,8 (repeatable)")
      ->type_name("KEY=V1,V2,...")->allow_extra_args(false)->required();
  sweep->add_option("--jobs", sw.jobs, "designs simulated at the same time")->check(positive);
  add_executor_option(sweep, sw.executor, "rank 0 owns the archive and prints the table, ranks 1..K-1 simulate the designs");
  sweep->add_option("--csv", sw.csv_path, "CSV of every design (default sweep.csv; empty = none)");
  sweep->add_option("--json", sw.json_path, "JSON of every design's full evaluation");
  sweep->add_option("--archive", sw.archive_path, "SQLite archive of the finished designs (default: CONFIG-STEM.sweep.db)");
  sweep->add_flag("--resume", sw.resume, "continue the sweep stored in the archive: designs already stored are not run again");
  // The archive's refusal of an existing sweep names these two, as it does for optimize and calibrate.
  sweep->add_flag("--overwrite", sw.overwrite, "replace an existing archive with a new sweep (otherwise refused)")->excludes("--resume");
  sweep->add_flag("--allow-version-change", sw.allow_version_change, "resume an archive made by another liftopt version or commit");

  app::TrajectoryOptions tr;
  CLI::App* trajectory = app.add_subcommand("trajectory", "single-ball release and impact model (SUNDIALS CVODE) over face angles and speeds");
  trajectory->add_option("config", tr.config, "mill configuration (TOML)")->required();
  add_set_option(trajectory, tr.overrides);
  trajectory->add_option("--face-angle", tr.face_angles_deg, "leading face angles from radial [deg], e.g. 10,20,30")->delimiter(',');
  trajectory->add_option("--speed", tr.speeds, "mill speeds as fractions of critical, e.g. 0.7,0.8,0.9")->delimiter(',');
  trajectory->add_option("--ball", tr.ball_diameter_m, "ball diameter [m] (default: the largest of the config)")->check(positive);
  trajectory->add_option("--friction", tr.friction, "ball-lifter friction coefficient (default: the smaller of the two materials')")->check(non_negative);
  trajectory->add_option("--charge-incline", tr.charge_incline_deg, "incline of the charge surface [deg]")->check(CLI::Range(0.0, 80.0));
  trajectory->add_option("--csv", tr.csv_path, "write the table as CSV");

  app::OptimizeOptions op;
  CLI::App* optimize = app.add_subcommand("optimize", "surrogate-driven multi-objective search over the lifter design space");
  optimize->add_option("config", op.config, "mill configuration (TOML) with a [search] table");
  add_set_option(optimize, op.overrides);
  optimize->add_option("--problem", op.problem, "a built-in test problem instead of a mill")->check(CLI::IsMember({"zdt1", "zdt2", "zdt3", "dtlz2"}));
  optimize->add_option("--noise", op.noise_fraction, "test problems: standard deviation of the Gaussian noise, as a fraction of each objective's range over the Pareto front")->check(CLI::Range(0.0, 1.0));
  optimize->add_option("--budget", op.budget, "evaluations in all, a resumed archive's included (ok and failed; invalid designs are not run; default: search.budget; 100 for --problem)")->check(positive);
  optimize->add_option("--batch", op.batch, "proposals per round (default: search.batch)")->check(positive);
  optimize->add_option("--jobs", op.jobs, "evaluations at once (worker processes)")->check(positive);
  add_executor_option(optimize, op.executor, "rank 0 searches, ranks 1..K-1 evaluate");
  optimize->add_option("--initial", op.initial_designs, "space-filling designs first (default: search.initial_designs)")->check(positive);
  optimize->add_option("--seed", op.seed, "seed of the search, from which each evaluation's own seed (its DEM run's) is made, 0 .. 2^64-1")->check(seed_check);
  optimize->add_option("--archive", op.archive_path, "SQLite archive (default: CONFIG-STEM.search.db)");
  optimize->add_flag("--resume", op.resume, "continue the search stored in the archive");
  optimize->add_flag("--overwrite", op.overwrite, "replace an existing archive with a new search (otherwise refused)");
  optimize->add_flag("--allow-version-change", op.allow_version_change, "resume an archive made by another liftopt version or commit");
  optimize->add_option("--cpu-budget", op.cpu_budget_s,
                       "stop starting evaluations once the archive's evaluations have taken this many CPU seconds (their wall "
                       "times added up, all fidelity levels); --budget still applies")
      ->check(positive);
  optimize->add_option("--evaluator-command", op.evaluator_command,
                       "evaluate each design with this command instead of the DEM (sets search.evaluator.command; README: external evaluator)");
  optimize->add_option("--json", op.json_path, "write the front and its hypervolume as JSON");
  optimize->add_option("--csv", op.csv_path, "CSV of every evaluation with its front membership (default pareto.csv)");
  optimize->add_option("--plot", op.plot_path, "Pareto plot, .svg or .png (default pareto.svg)");

  app::ParetoOptions pa;
  CLI::App* pareto = app.add_subcommand("pareto", "print and plot the Pareto front of a stored search");
  pareto->add_option("archive", pa.archive_path, "SQLite archive of a search (written by optimize, or by ask and tell)")->required();
  pareto->add_option("--json", pa.json_path, "write the front and its hypervolume as JSON");
  pareto->add_flag("--all-levels", pa.all_levels,
                   "multi-fidelity archive: list every evaluation with its fidelity level and draw every level (the front is "
                   "still of the full level)");
  pareto->add_option("--csv", pa.csv_path, "CSV of every evaluation (default pareto.csv)");
  pareto->add_option("--plot", pa.plot_path, "Pareto plot, .svg or .png (default pareto.svg)");

  app::CalibrateOptions ca;
  CLI::App* calibrate = app.add_subcommand("calibrate", "fit material parameters to measured power draws and regress measured on predicted power (seed 000 section 3)");
  calibrate->add_option("config", ca.config, "base mill configuration (TOML)")->required();
  add_set_option(calibrate, ca.overrides);
  calibrate->add_option("--measured", ca.measured_path, "CSV: one row per measured setup (its differing config keys and measured_net_power_W)")->required();
  calibrate->add_option("--fit", ca.fit, "a material parameter to fit, e.g. materials.glass.friction or materials.a.kn_N_m+materials.b.kn_N_m=1e5:1e7 (repeatable)")
      ->type_name("KEY[+KEY][=LO:HI]")->delimiter(',')->allow_extra_args(false);
  calibrate->add_flag("--coefficient-only", ca.coefficient_only, "no fit: simulate the setups as configured and regress measured on predicted power");
  calibrate->add_option("--budget", ca.budget, "parameter sets to simulate, each = every setup (default 4 + 4 x fitted parameters)")->check(positive);
  calibrate->add_option("--method", ca.method, "auto (surrogate under 10 sets per parameter), surrogate (GP + expected improvement) or direct (NLopt)")
      ->check(CLI::IsMember({"auto", "surrogate", "direct"}));
  calibrate->add_option("--jobs", ca.jobs, "DEM runs at once")->check(positive);
  add_executor_option(calibrate, ca.executor, "rank 0 fits, ranks 1..K-1 simulate the parameter sets");
  calibrate->add_option("--seed", ca.seed, "seed of every DEM run (the same for every parameter set), 0 .. 2^64-1")->check(seed_check);
  calibrate->add_option("--archive", ca.archive_path, "SQLite archive of the fit (default: CONFIG-STEM.calibrate.db)");
  calibrate->add_flag("--resume", ca.resume, "continue the fit stored in the archive");
  calibrate->add_flag("--overwrite", ca.overwrite, "replace an existing archive with a new fit (otherwise refused)");
  calibrate->add_flag("--allow-version-change", ca.allow_version_change, "resume an archive made by another liftopt version or commit");
  calibrate->add_option("--json", ca.json_path, "write the result as JSON");
  calibrate->add_option("--csv", ca.csv_path, "write the per-setup table as CSV");

  // ask / tell: a search driven from outside, one design at a time (optimizer/ask_tell.hpp)
  app::AskOptions ak;
  CLI::App* ask = app.add_subcommand("ask", "hand out the next designs of a search as design request JSON lines, reserved in its archive");
  ask->add_option("archive", ak.archive_path, "SQLite archive of the search (created from --config when missing)")->required();
  ask->add_option("--config", ak.config, "mill configuration (TOML) with a [search] table; needed to create the archive, stored in it");
  add_set_option(ask, ak.overrides);
  ask->add_option("--count", ak.count, "designs to hand out (default 1)")->check(positive);
  ask->add_option("--seed", ak.seed, "seed of a new search, 0 .. 2^64-1 (default: the archive's; 1 for a new one)")->check(seed_check)
      ->each([&ak](const std::string&) { ak.seed_given = true; });
  ask->add_option("--expire-after", ak.expire_after_h, "hours after which a design never told is handed out again (default: the archive's; 24)")
      ->check(positive);
  ask->add_option("--wait", ak.lock_wait_s, "seconds to wait while another ask, tell or optimize holds the archive (default 10)")
      ->check(CLI::Range(0.0, 86400.0));
  ask->add_flag("--allow-version-change", ak.allow_version_change, "continue an archive made by another liftopt version or commit");
  ask->add_flag("--list", ak.list, "only list the reservations waiting for their result (live and expired)");
  app::TellOptions tl;
  CLI::App* tell = app.add_subcommand("tell", "store the result of a design handed out by ask");
  tell->add_option("archive", tl.archive_path, "SQLite archive of the search")->required();
  tell->add_option("--id", tl.id, "the reservation id ask printed")->required()->check(positive);
  tell->add_option("--wait", tl.lock_wait_s, "seconds to wait while another ask, tell or optimize holds the archive (default 10)")
      ->check(CLI::Range(0.0, 86400.0));
  tell->add_flag("--allow-version-change", tl.allow_version_change, "continue an archive made by another liftopt version or commit");
  tell->add_option("--result", tl.result_path, "result document: {\"objectives\": {...}} or {\"error\": \"...\"}")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (launcher_rank() == 0) app.exit(e);
    return leave_after_rank_0(launcher_rank(), exit_input_error);
  }

  // With --executor mpi only rank 0 reports errors (every rank meets the same ones). The session outlives the
  // try block: rank 0 prints before MPI_Finalize, a fence the other ranks wait at, so no rank's exit status can
  // make mpirun abort the job before rank 0's message is out.
  int rank = launcher_rank();
  std::optional<optimizer::mpi::Session> mpi;
  const auto finish = [&](int status) {
    std::cerr.flush();
    const bool in_session = mpi.has_value();
    mpi.reset();
    return in_session ? status : leave_after_rank_0(rank, status);
  };
  try {
    // MPI only for a run that asks for it (a plain run needs no mpirun), once per process
    const std::pair<CLI::App*, const std::string*> executors[] = {{optimize, &op.executor}, {sweep, &sw.executor}, {calibrate, &ca.executor}};
    for (const auto& [cmd, executor] : executors) {
      if (!*cmd || *executor != "mpi") continue;
      if (cmd->count("--jobs") > 0)
        throw core::InputError(cmd->get_name() + " --jobs: refused with --executor mpi (the worker ranks are the jobs: `mpirun -n K` gives K-1)");
      if (cmd == calibrate) app::check_calibrate_on_mpi(ca);
      mpi.emplace(argc, argv);
      rank = optimizer::mpi::rank();
    }
    if (*geometry) return app::run_geometry(geo);
    if (*evaluate) return app::run_evaluate(ev);
    if (*sweep) return app::run_sweep(sw);
    if (*grind) return app::run_grind(gd);
    if (*trajectory) return app::run_trajectory(tr);
    if (*optimize) return app::run_optimize(op);
    if (*pareto) return app::run_pareto(pa);
    if (*calibrate) return app::run_calibrate(ca);
    if (*ask) return app::run_ask(ak);
    if (*tell) return app::run_tell(tl);
  } catch (const core::InputError& e) {
    for (const auto& p : e.problems())
      if (rank == 0) std::cerr << "liftopt: error: " << p << '\n';
    return finish(exit_input_error);
  } catch (const core::RunError& e) {
    if (rank == 0) std::cerr << "liftopt: run failed: " << e.what() << '\n';
    return finish(exit_run_error);
  } catch (const std::exception& e) {
    std::cerr << "liftopt: internal error: " << e.what() << '\n';
    return finish(exit_internal_error);
  }
  return exit_internal_error;
}
