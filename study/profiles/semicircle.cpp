// The semicircular bar: its height is its radius.
#include "study/lifter_profiles.hpp"

namespace liftopt::study {

ProfileReader semicircle_reader() {
  return {"semicircle", {"height_m"}, {}, [](LifterTable& t) -> geometry::LifterProfile {
            return geometry::Semicircle{t.height().value_or(0)};
          }};
}

}  // namespace liftopt::study
