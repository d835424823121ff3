// `osclab gradescope LAB.lua -o autograder.zip`: the autograder bundle Gradescope runs.
//   setup.sh        run once as root when the image is built: Debian packages, then osclab built
//                   from the sources bundled under osclab/ and installed on the PATH
//   run_autograder  run per submission: grades /autograder/submission into
//                   /autograder/results/results.json, which it writes even when the grader fails
//   osclab/         this project's sources (engine, bindings, grader, app, plot, CMake)
//   course/         the lab script, its reference solution, starter and handout, and the files
//                   it loaded (dofile, loadfile, require: shared helpers), at their relative places
//   README.md       what the bundle is, and how to try it locally in Gradescope's layout
// OSCLAB_AUTOGRADER_ROOT (default /autograder) and OSCLAB_BIN (default osclab) let a test run
// run_autograder against a temporary folder and a freshly built binary.
#pragma once

#include <string>
#include <vector>

#include "grader/lab/lab.hpp"

namespace osclab::grader {

/// Writes the zip (whole or not at all) and returns the names of its entries.
/// Throws std::runtime_error naming what is missing.
std::vector<std::string> writeGradescopeZip(const Lab& lab, const std::string& sourceDir, const std::string& zipPath);

}  // namespace osclab::grader
