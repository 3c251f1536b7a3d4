// The rectangular bar: height and base width.
#include "study/lifter_profiles.hpp"

namespace liftopt::study {

ProfileReader rectangular_reader() {
  return {"rectangular", {"height_m", "width_m", "height_width_ratio"}, {}, [](LifterTable& t) -> geometry::LifterProfile {
            const auto h = t.height();
            const auto w = t.width(h);
            return geometry::Rectangular{h.value_or(0), w.value_or(0)};
          }};
}

}  // namespace liftopt::study
