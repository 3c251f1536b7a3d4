#include "study/progress.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>

#include "core/files.hpp"
#include "core/text.hpp"

namespace liftopt::study {

std::string progress_text(const dem::ProgressInfo& p, const RunScale& scale) {
  std::ostringstream os;
  const bool settle = p.phase == "settle";
  if (settle) os << "settle " << core::format_number(p.phase_done, 3) << " s of at most " << core::format_number(p.phase_total, 3) << " s";
  else os << p.phase << " " << core::format_number(p.phase_done, 3) << "/" << core::format_number(p.phase_total, 3) << " rev";
  const double steps = static_cast<double>(p.steps);
  if (scale.timestep_s > 0) os << ", simulated " << core::format_number(steps * scale.timestep_s, 3) << " s";
  // steps left = time left x step rate; the share of the run done is over the steps known to lie ahead
  const double left = p.eta_seconds * p.steps_per_second;
  if (steps + left > 0) os << ", " << std::lround(100 * steps / (steps + left)) << " % done";
  if (scale.particles > 0) os << ", " << core::format_number(p.steps_per_second * scale.particles / 1e6, 3) << " M particle-steps/s";
  else os << ", " << core::format_number(p.steps_per_second / 1e3, 3) << " k steps/s";
  os << ", " << std::lround(p.wall_seconds) << " s elapsed, about " << std::lround(p.eta_seconds) << " s left";
  return os.str();
}

ProgressReporter::ProgressReporter(const ProgressOptions& o, bool terminal, const RunScale& scale) {
  using Mode = ProgressOptions::Mode;
  if (o.mode == Mode::none) return;
  enabled_ = true;
  redraw_ = o.mode == Mode::automatic && terminal;
  progress_.interval_s = redraw_ ? 0.5 : o.line_interval_s;
  const bool redraw = redraw_;
  progress_.callback = [redraw, scale](const dem::ProgressInfo& p) {
    const std::string text = progress_text(p, scale);
    if (redraw) std::cerr << "\r  " << text << "   " << std::flush;  // padding clears a longer previous line
    else std::cerr << "  " << text << "\n" << std::flush;
  };
}

void ProgressReporter::finish() const {
  if (enabled_ && redraw_) std::cerr << "\r" << std::string(110, ' ') << "\r" << std::flush;
}

}  // namespace liftopt::study
