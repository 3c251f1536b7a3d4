// The trapezoidal bar: height, base width, and the top width or the faces' lean.
#include <cmath>

#include "core/units.hpp"
#include "study/lifter_profiles.hpp"

namespace liftopt::study {

ProfileReader trapezoidal_reader() {
  return {"trapezoidal",
          {"height_m", "width_m", "height_width_ratio", "top_width_m", "face_angle_deg"},
          {profile_number_key("lifters.top_width_m", "m", 0, 10, false, false, "width of the top face (or face_angle_deg)",
                              "trapezoidal"),
           profile_number_key("lifters.face_angle_deg", "deg", 0, 90, false, true,
                              "lean of each face from the radial direction (or top_width_m)", "trapezoidal")},
          [](LifterTable& t) -> geometry::LifterProfile {
            const auto h = t.height();
            const auto w = t.width(h);
            double top = 0;
            if (t.exactly_one("top_width_m", "face_angle_deg")) {
              if (t.contains("top_width_m")) {
                top = t.number("top_width_m", true).value_or(0);
              } else if (const auto a = t.number("face_angle_deg", true); a && h && w) {
                // face angle from the radial direction: each face leans inward by h tan(a)
                top = *w - 2 * *h * std::tan(core::deg_to_rad(*a));
              }
            }
            return geometry::Trapezoidal{h.value_or(0), w.value_or(0), top};
          }};
}

}  // namespace liftopt::study
