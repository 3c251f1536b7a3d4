#include "study/search_objective.hpp"

#include "objectives/objective_table.hpp"

namespace liftopt::study {

SearchObjective objective_from_archive_name(const std::string& s) {
  SearchObjective o;
  const auto colon = s.rfind(':');
  o.name = s.substr(0, colon);
  o.maximize = colon != std::string::npos && s.substr(colon + 1) == "max";
  // a name this liftopt does not know (an archive of another version) keeps an empty unit
  if (const objectives::ObjectiveInfo* k = objectives::find_objective(o.name)) o.unit = k->unit;
  return o;
}

}  // namespace liftopt::study
