// `osclab new-lab NAME`: a working skeleton (script, handout, starter, reference solution).
#pragma once

#include <string>
#include <vector>

namespace osclab::app {

/// Writes labs/NAME.lua, docs/labs/NAME.md, starters/NAME.lua and solutions/NAME.lua under
/// `root` and returns their paths. Refuses (std::runtime_error naming the file) to overwrite,
/// and (std::invalid_argument) a NAME that is not [A-Za-z0-9_-]+.
std::vector<std::string> writeLabSkeleton(const std::string& root, const std::string& name, const std::string& title);

}  // namespace osclab::app
