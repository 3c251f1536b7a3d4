// The ladder bar: height, base width and its steps.
#include "study/lifter_profiles.hpp"

namespace liftopt::study {

ProfileReader ladder_reader() {
  return {"ladder",
          {"height_m", "width_m", "height_width_ratio", "step_count"},
          {profile_integer_key("lifters.step_count", 1, 50, "steps of a ladder bar (default 2)", "ladder")},
          [](LifterTable& t) -> geometry::LifterProfile {
            const auto h = t.height();
            const auto w = t.width(h);
            const auto steps = t.integer("step_count", false).value_or(2);
            return geometry::Ladder{h.value_or(0), w.value_or(0), static_cast<int>(steps)};
          }};
}

}  // namespace liftopt::study
