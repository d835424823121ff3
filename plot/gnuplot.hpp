// Internal to plot/: running gnuplot on a script and turning its output into a PlotResult.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "plot/plot.hpp"

namespace osclab::plot::detail {

/// What a child process did.
struct ProcessOutcome {
  int exitCode = -1;        // exit status, or -1 if killed by a signal
  bool timedOut = false;    // killed after the timeout
  std::string standardOutput, standardError;
};

/// Runs `executable` with `arguments` (argv[1..]; no shell), stdin from /dev/null, capturing
/// stdout and stderr. A child still running after `timeoutSeconds` is killed (its process
/// group, which it leads) and reported as timedOut. Throws PlotError if it cannot be started.
ProcessOutcome runProcess(const std::string& executable, const std::vector<std::string>& arguments,
                          double timeoutSeconds);

/// A plot ready for gnuplot: the script body (everything after `set terminal` / `set output`)
/// and the data files it reads. The body refers to data file k as DATA(k): the placeholder
/// "@@DATA<k>@@" is replaced by the file's quoted absolute path.
struct Job {
  std::string body;
  std::vector<std::string> dataFiles;  // contents
  int defaultWidth = 900, defaultHeight = 600;            // pixels
  int defaultColumns = 100, defaultLines = 30;            // terminal characters
  bool animation = false;                                 // .gif only, with gifDelay
  int gifDelay = 5;                                       // 1/100 s per frame
};

/// "@@DATA<k>@@": where the quoted path of data file k goes in Job::body.
std::string dataRef(int k);

/// Checks the output (extension, terminal), finds gnuplot, runs the job and writes the result.
/// Throws PlotError for bad output, gnuplot errors (with its stderr), and timeouts.
PlotResult render(const Job& job, const Output& output, const GnuplotSettings& settings);

/// The lower-case extension of `path` with its dot (".png"), or "" if none.
std::string extensionOf(const std::string& path);

/// The largest magnitude written to gnuplot. gnuplot takes any value above about 8.99e307 (its
/// VERYLARGE) for undefined and fails on "all points y value undefined", and a range between
/// -1.7e308 and 1.7e308 overflows; recordings hold what a solution's torques made, any double.
constexpr double kLargestPlotted = 1e300;

/// Whether gnuplot can draw `v`: finite, at most kLargestPlotted in magnitude.
bool plottable(double v);

/// Formats a number for a data file: shortest round-trip form; values that are not plottable as
/// NaN (gnuplot leaves such points out: a plot must say so where it matters, see plotTimeSeries);
/// subnormal values (below 2.2e-308, e.g. 5e-324) as 0, where gnuplot cannot widen a range
/// ("y_min should not equal y_max").
std::string number(double v);

}  // namespace osclab::plot::detail
