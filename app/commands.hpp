#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "study/document.hpp"

/// The liftopt commands, one function each; main.cpp only parses the command line. Each returns the exit status
/// and throws core::InputError for what the user can fix (exit 2) or core::RunError for a run gone wrong (exit 3).
namespace liftopt::app {

struct GeometryOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string stl_path;            ///< empty: no STL
  bool stl_ascii = true;
  double chord_tolerance_m = 2e-4; ///< STL tessellation of the shell and arcs
  std::string picture_path;        ///< empty: no picture; .png or .svg: the dimensioned layout
};
int run_geometry(const GeometryOptions& o);

}  // namespace liftopt::app

namespace liftopt::app {

struct EvaluateOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string design_file;  ///< optional TOML-like file of `key = value` design overrides
  std::string json_path, csv_path;
  bool quiet = false;                ///< no progress at all
  bool progress = false;             ///< progress as plain lines even on a terminal (default: redrawn there)
  double progress_interval_s = 5;    ///< between plain progress lines (off a terminal, or with progress)
  std::string snapshot_path;  ///< empty: none; .png/.svg: end view of the charge (FILE-000.EXT ... when snapshots > 1)
  int snapshots = 1;          ///< frames evenly spaced over the last revolution (for --snapshot and --vtk)
  std::string plots_dir;      ///< empty: none; else power_energy.png and collision_spectrum.png in it
  std::string vtk_dir;        ///< empty: none; else ParaView .vtp frames and liftopt.pvd in it
};
int run_evaluate(const EvaluateOptions& o);

struct GrindOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string from_json;    ///< empty: run the DEM; else an evaluation JSON (evaluate --json) whose spectra are used
  std::string json_path;    ///< empty: none; else the grinding figures as JSON
  std::string plots_dir;    ///< empty: none; else grinding_passing.png and breakage_rates.png in it
  bool quiet = false;
};
int run_grind(const GrindOptions& o);

/// Reads a design file: one `section.key = value` per line (TOML value syntax), # comments; returns each line
/// with its position (file:line, for messages) and its typed value.
struct DesignLine {
  std::string where;        ///< "design.toml:3"
  study::KeyValue value;
  std::string text;         ///< "lifters.height_m=0.008": the key and the value as the line writes them, for messages
};
std::vector<DesignLine> read_design_file(const std::string& path);

}  // namespace liftopt::app

namespace liftopt::app {

struct SweepOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::vector<std::string> grids;  ///< "key=v1,v2,v3", one per swept key (full factorial)
  int jobs = 1;
  std::string executor = "processes";  ///< processes | mpi (ranks 1..K-1 of `mpirun -n K` simulate)
  std::string csv_path = "sweep.csv";
  std::string json_path;
  std::string archive_path;  ///< default: <config stem>.sweep.db; every finished design is stored as it finishes
  bool resume = false;       ///< skip the designs already stored in the archive
  bool overwrite = false;             ///< replace an existing archive instead of refusing it
  bool allow_version_change = false;  ///< resume an archive made by another liftopt build
};
int run_sweep(const SweepOptions& o);

}  // namespace liftopt::app

namespace liftopt::app {

struct TrajectoryOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::vector<double> face_angles_deg;  ///< empty: the config lifter's leading face angle
  std::vector<double> speeds;           ///< fractions of critical; empty: the config's speed
  double ball_diameter_m = 0;           ///< 0: the largest ball of the config
  double friction = -1;                 ///< < 0: the smaller of the ball's and the lifter's friction
  double charge_incline_deg = 35;       ///< dynamic angle of repose of the charge surface
  std::string csv_path;
};
int run_trajectory(const TrajectoryOptions& o);

}  // namespace liftopt::app

namespace liftopt::app {

struct OptimizeOptions {
  std::string config;                 ///< empty with --problem
  std::vector<std::string> overrides;
  std::string problem;                ///< zdt1 | zdt2 | zdt3 | dtlz2: a built-in test problem instead of a mill
  double noise_fraction = 0;          ///< test problems: Gaussian noise, fraction of each objective's front range
  int budget = 0;                     ///< 0: search.budget of the config (100 for test problems)
  int batch = 0;                      ///< 0: search.batch of the config
  int jobs = 1;
  std::string executor = "processes";  ///< processes | mpi (ranks 1..K-1 of `mpirun -n K` evaluate)
  int initial_designs = 0;            ///< 0: search.initial_designs of the config
  std::uint64_t seed = 1;
  std::string archive_path;           ///< default: <config stem>.search.db
  bool resume = false;
  bool overwrite = false;             ///< replace an existing archive instead of refusing it
  bool allow_version_change = false;  ///< resume an archive made by another liftopt build
  std::string evaluator_command;      ///< sets search.evaluator.command: an outside command evaluates the designs
  double cpu_budget_s = 0;            ///< --cpu-budget: stop once the evaluations' wall times add up to it [s]; 0: none
  std::string json_path;
  std::string csv_path = "pareto.csv";
  std::string plot_path = "pareto.svg";
};
int run_optimize(const OptimizeOptions& o);

struct ParetoOptions {
  std::string archive_path;
  bool all_levels = false;            ///< multi-fidelity archive: list and draw every level's rows, not only the full one's
  std::string json_path;
  std::string csv_path = "pareto.csv";
  std::string plot_path = "pareto.svg";
};
int run_pareto(const ParetoOptions& o);

}  // namespace liftopt::app

namespace liftopt::app {

struct CalibrateOptions {
  std::string config;
  std::vector<std::string> overrides;
  std::string measured_path;          ///< CSV of measured setups (README: "calibrate")
  std::vector<std::string> fit;       ///< "KEY", "KEY=LO:HI", "KEY1+KEY2[=LO:HI]"
  bool coefficient_only = false;      ///< no fit: simulate the setups as configured and regress
  int budget = 0;                     ///< parameter sets simulated; 0: 4 + 4 x parameters
  std::string method = "auto";        ///< auto | surrogate | direct
  int jobs = 1;
  std::string executor = "processes";  ///< or mpi: the fit's parameter sets on ranks 1..K-1 (surrogate method only)
  std::uint64_t seed = 1;
  std::string archive_path;           ///< default: <config stem>.calibrate.db
  bool resume = false;
  bool overwrite = false;             ///< replace an existing archive instead of refusing it
  bool allow_version_change = false;  ///< resume an archive made by another liftopt build
  std::string json_path, csv_path;
};
int run_calibrate(const CalibrateOptions& o);
/// Refuses (core::InputError) what calibrate cannot spread over MPI ranks: --coefficient-only (one parameter set)
/// and the direct method (NLopt asks for one set at a time). Called before MPI starts, so it needs no mpirun.
void check_calibrate_on_mpi(const CalibrateOptions& o);

}  // namespace liftopt::app

namespace liftopt::app {

/// `liftopt ask ARCHIVE`: hands out the next designs of a search (optimizer/ask_tell.hpp), one design request
/// JSON line each (study/design_request.hpp) with its reservation "id".
struct AskOptions {
  std::string archive_path;
  std::string config;                 ///< required for a new archive; else the one stored in the archive
  std::vector<std::string> overrides;
  int count = 1;
  bool seed_given = false;            ///< --seed given (else the archive's, 1 for a new one)
  std::uint64_t seed = 1;
  double expire_after_h = 0;          ///< 0: the archive's (24 h for a new one)
  double lock_wait_s = 10;            ///< how long to wait for another ask/tell/optimize on the archive
  bool allow_version_change = false;  ///< continue an archive made by another liftopt build
  bool list = false;                  ///< only list the reservations not yet told
};
int run_ask(const AskOptions& o);

/// `liftopt tell ARCHIVE --id N --result FILE`: stores the result document (optimizer/result_document.hpp) of
/// a reservation.
struct TellOptions {
  std::string archive_path;
  std::int64_t id = 0;
  std::string result_path;
  double lock_wait_s = 10;  ///< how long to wait for another ask/tell/optimize on the archive
  bool allow_version_change = false;  ///< continue an archive made by another liftopt build
};
int run_tell(const TellOptions& o);

}  // namespace liftopt::app
