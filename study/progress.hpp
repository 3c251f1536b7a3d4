#pragma once
#include <string>

#include "dem/simulate.hpp"

/// Progress of a DEM run on stderr: a line redrawn in place on a terminal, or one plain line per interval
/// elsewhere (batch jobs, notebooks, `2>log`), where carriage returns would pile up in the log.
namespace liftopt::study {

/// How a run shows its progress.
struct ProgressOptions {
  enum class Mode {
    none,       ///< nothing
    automatic,  ///< redrawn every 0.5 s on a terminal; one line every `line_interval_s` elsewhere
    lines,      ///< one line every `line_interval_s`, terminal or not
  };
  Mode mode = Mode::none;
  double line_interval_s = 5;
};

/// What turns a step count into simulated time and particle-steps.
struct RunScale {
  double timestep_s = 0;
  int particles = 0;
};

/// One progress report as text, without line ending: phase and its progress, simulated time, % of the run done,
/// particle-steps/s and the expected time left, e.g. "measure 1.20/3 rev, simulated 2.41 s, 71 % done,
/// 3.12 M particle-steps/s, 12 s elapsed, about 5 s left". The settling phase has no known end, so its % counts
/// only the spin-up and the window ahead.
std::string progress_text(const dem::ProgressInfo& p, const RunScale& scale);

/// A progress reporter writing to stderr as `options` say (`terminal`: whether stderr is one). `finish()` clears
/// a redrawn line. Disabled (callback empty) for Mode::none.
class ProgressReporter {
 public:
  ProgressReporter(const ProgressOptions& options, bool terminal, const RunScale& scale);
  /// The callback for dem::simulate; nullptr when nothing is shown.
  const dem::Progress* progress() const { return enabled_ ? &progress_ : nullptr; }
  /// Clears the redrawn line (nothing for plain lines).
  void finish() const;

 private:
  dem::Progress progress_;
  bool enabled_ = false;
  bool redraw_ = false;
};

}  // namespace liftopt::study
