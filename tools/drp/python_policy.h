// Scoring a Python submission file (policy(obs, env)) through the drop-in skylane.drp.
#pragma once

#include <string>
#include <vector>

#include "score.h"

namespace skylane::drp {

// True when the --policy value names a Python file (ends in ".py").
bool IsPythonPolicy(const std::string& policy);

// Runs `python3 -m skylane.drp.score` (the challenge's scoring loop over the drop-in) on the
// problems file with options.policy as the submission, and returns its per-problem fields plus
// the lower bounds computed here. The interpreter is $SKYLANE_PYTHON or the one the package was
// built for; the package is found on $SKYLANE_PYTHON_DIR or the build tree's python/ folder.
// Throws std::runtime_error when the scorer fails (its messages go to stderr).
Score RunPythonScore(const std::vector<Problem>& problems, const std::string& problems_path,
                     const ScoreOptions& options, bool want_actions);

}  // namespace skylane::drp
