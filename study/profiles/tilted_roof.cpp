// The tilted-roof bar (the Tehran paper's Figure 6): an upright base under a roof that slopes down towards the
// trailing side.
#include "core/text.hpp"
#include "study/lifter_profiles.hpp"

namespace liftopt::study {

ProfileReader tilted_roof_reader() {
  return {"tilted_roof",
          {"height_m", "width_m", "height_width_ratio", "base_height_m", "base_height_fraction", "tilted_height_m"},
          {profile_number_key("lifters.base_height_m", "m", 0, 10, true, false,
                              "height of the upright base of a tilted-roof bar", "tilted_roof"),
           profile_number_key("lifters.base_height_fraction", "", 0, 1, true, true,
                              "base height as a fraction of the total (default 0.5; or base_height_m)", "tilted_roof"),
           profile_number_key("lifters.tilted_height_m", "m", 0, 10, true, false,
                              "height of the tilted roof above the base (or height_m)", "tilted_roof")},
          [](LifterTable& t) -> geometry::LifterProfile {
            // Total height and base height: height_m or tilted_height_m, and base_height_m or base_height_fraction
            // (of the total; default 0.5, the Tehran paper's Figure 6 "4 + 4 mm" and "6 + 6 mm" designs).
            std::optional<double> total, base, tilted;
            if (t.contains("base_height_m") && t.contains("base_height_fraction"))
              t.problem("base_height_fraction", "give either base_height_m or base_height_fraction, not both");
            const auto fraction = t.number("base_height_fraction", false);
            if (t.contains("height_m") && t.contains("tilted_height_m"))
              t.problem("tilted_height_m", "give either height_m or tilted_height_m, not both");
            if (t.contains("tilted_height_m")) {
              tilted = t.number("tilted_height_m", true);
              base = t.number("base_height_m", t.active());
              if (tilted && base) total = *tilted + *base;
            } else {
              total = t.height();
              if (t.contains("base_height_m")) base = t.number("base_height_m", true);
              else if (total) base = *total * fraction.value_or(0.5);
              if (total && base) {
                if (*base >= *total)
                  t.problem("base_height_m", "must be below height_m (got " + core::format_general(*base, 10) +
                                                 " m; height_m = " + core::format_general(*total, 10) + " m)");
                else
                  tilted = *total - *base;
              }
            }
            const auto w = t.width(total);
            return geometry::TiltedRoof{base.value_or(0), tilted.value_or(0), w.value_or(0)};
          }};
}

}  // namespace liftopt::study
