#pragma once
#include <string>
#include <vector>

#include "study/document.hpp"
#include "study/spec.hpp"

/// The config check: a study's settings (study/document.hpp), from whatever file format, turned into a checked
/// MillSpec. Every problem is reported as `WHERE: key: what is wrong (got X; allowed Y)`, all of them at once,
/// through core::InputError; WHERE is `file:line:col`, or what set the key on top of the file (`--set KEY=VALUE`,
/// `design KEY=VALUE`, a measured setup's row).
namespace liftopt::study {

/// Checks `source` and turns it into a MillSpec. Throws core::InputError listing every problem.
MillSpec read_spec(const SpecSource& source);

/// `base` with `values` set on top (a design, a sweep point, a calibration setup), checked. A problem with one of
/// them is reported as set by `set_by` followed by its KEY=VALUE, e.g. "design lifters.height_m=0.2".
MillSpec read_spec_with(const SpecSource& base, const std::vector<KeyValue>& values, const std::string& set_by);

}  // namespace liftopt::study
