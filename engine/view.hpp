// The live view, `osclab LAB.lua --view`: recorded runs played back in Simbody's visualizer
// (the simbody-visualizer program, driven through SimTK::Visualizer), the arm drawn from its
// joint positions (links as rods, joints as spheres), the target and the desired path, the tip's
// trail, in real time or slowed down, with a menu to replay a run or pick another. Plain C++ at
// this interface; Simbody stays inside engine/view.cpp.
#pragma once

#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/types.hpp"

namespace osclab {

/// One run to show: frames at times t, each the arm's joint positions (base first, tip last).
struct ViewRun {
  std::string title;                      // "experiment: label"
  int dim = 2;                            // 2: planar (x-y), 3: spatial (z up), 1: a mass on a rail
  std::vector<double> t;
  std::vector<std::vector<Vec3>> joints;  // one per frame
  std::vector<Vec3> desired;              // one per frame, or empty
  std::vector<Vec3> targets;
  std::string diverged;                   // why, when the run diverged
};

struct ViewOptions {
  double speed = 1;                       // 1: real time; 0.25: four times slower
  bool once = false;                      // play every run once and return (scripts, tests)
  std::function<bool()> stop;             // polled: true ends the view (Ctrl-C)
};

/// The view cannot open: no display, no simbody-visualizer program. what() says which and
/// what to do.
class ViewUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Plays `runs` in a visualizer window, printing what it shows (and the camera of planar
/// views: "camera: centre (x, y), distance d m, field of view f rad") on `log`. Returns when
/// every run was played (once), or the menu's "quit" was picked, or stop() says so, or the window
/// closed (said on `log`). A visualizer that crashed is restarted on the same run (at most three
/// times, then this throws). Throws ViewUnavailable before any window opens when it cannot.
void viewRuns(const std::vector<ViewRun>& runs, const ViewOptions& options, std::ostream& log);

}  // namespace osclab
