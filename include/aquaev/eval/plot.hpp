#pragma once
/// \file Figures of an evaluation (library aquaev_eval_plot: eval + viz).

#include <string>
#include <vector>

#include "aquaev/eval/metrics.hpp"
#include "aquaev/viz/plot.hpp"

namespace aquaev::eval {

/// Two panels: top view (x-y, equal axes) of the associated ground truth and the aligned estimate,
/// and the ATE over time (seconds from the first associated estimate stamp).
std::vector<viz::Panel> evaluation_panels(const AlignedPair& pair, const AteResult& ate);

/// Writes evaluation_panels(...) side by side to a PNG; throws InputError when it cannot.
void save_evaluation_plot(const std::string& path, const AlignedPair& pair, const AteResult& ate);

}  // namespace aquaev::eval
