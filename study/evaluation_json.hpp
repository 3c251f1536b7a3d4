#pragma once
#include <nlohmann/json_fwd.hpp>

#include "study/evaluation.hpp"
#include "study/spec.hpp"

/// One evaluation as a document: what `liftopt evaluate --json` writes and the Python module's evaluate()
/// returns, built in one place so the two cannot drift apart.
namespace liftopt::study {

/// evaluation_json (the fixed keys, README "JSON output") and, for a config with an [ore], the grinding figures
/// under "grinding" with what `grind --from` needs to redo the grind for another ore.
nlohmann::json evaluation_document(const MillSpec& config, const Evaluation& e);

}  // namespace liftopt::study
