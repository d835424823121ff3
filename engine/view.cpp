// The live view in Simbody's visualizer (see view.hpp).
#include "engine/view.hpp"

#include <Simbody.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <thread>
#include <fstream>
#include <memory>
#include <string>
#include <cstring>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace osclab {

namespace {

// The report's colours (report/assets/report.js), so a run looks the same in both.
const SimTK::Vec3 kColours[] = {{0.122, 0.467, 0.706}, {0.839, 0.153, 0.157}, {0.173, 0.627, 0.173},
                                {0.580, 0.404, 0.741}, {1.000, 0.498, 0.055}, {0.090, 0.745, 0.812}};
constexpr double kFieldOfView = 0.8;  // [rad], vertical

SimTK::Vec3 toSimTK(const Vec3& v) { return SimTK::Vec3(v(0), v(1), v(2)); }

/// The folder the visualizer is started from: links named as Simbody looks for it (Debian's
/// library, built without NDEBUG, asks for "simbody-visualizer_d"), to the installed program.
std::string visualizerFolder() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("OSCLAB_SIMBODY_VISUALIZER")) candidates.push_back(env);
  for (const char* p : {"/usr/lib/x86_64-linux-gnu/simbody/libexec/simbody-visualizer",
                        "/usr/lib/aarch64-linux-gnu/simbody/libexec/simbody-visualizer",
                        "/usr/libexec/simbody/simbody-visualizer", "/usr/local/libexec/simbody/simbody-visualizer"})
    candidates.push_back(p);
  std::string program;
  for (const std::string& c : candidates)
    if (::access(c.c_str(), X_OK) == 0) {
      program = c;
      break;
    }
  if (program.empty())
    throw ViewUnavailable("--view: Simbody's visualizer program (simbody-visualizer) was not found (looked in "
                          "/usr/lib/<arch>/simbody/libexec, /usr/libexec/simbody, /usr/local/libexec/simbody, "
                          "$OSCLAB_SIMBODY_VISUALIZER); Debian ships it in libsimbody3.7");
  const char* tmp = std::getenv("TMPDIR");
  fs::path dir = fs::path(tmp && *tmp ? tmp : "/tmp") / ("osclab-visualizer-" + std::to_string(::getpid()));
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (const char* name : {"simbody-visualizer", "simbody-visualizer_d"}) {
    fs::remove(dir / name, ec);
    fs::create_symlink(program, dir / name, ec);
  }
  return dir.string() + "/";
}

/// Draws the current frame of the current run: rods between joints, spheres at joints, the tip
/// in the run's colour, its trail, the target and the desired path.
class ArmDrawing : public SimTK::DecorationGenerator {
 public:
  const ViewRun* run = nullptr;
  std::size_t frame = 0;
  SimTK::Vec3 colour = kColours[0];
  double scale = 1;  // rods and spheres in proportion to the arm's reach

  void generateDecorations(const SimTK::State&, SimTK::Array_<SimTK::DecorativeGeometry>& out) override {
    if (!run || run->joints.empty()) return;
    const std::vector<Vec3>& joints = run->joints[std::min(frame, run->joints.size() - 1)];
    for (const Vec3& target : run->targets)
      out.push_back(SimTK::DecorativeSphere(0.03 * scale).setTransform(toSimTK(target)).setColor(SimTK::Black));
    for (std::size_t k = 1; k < run->desired.size(); ++k)
      out.push_back(SimTK::DecorativeLine(toSimTK(run->desired[k - 1]), toSimTK(run->desired[k]))
                        .setColor(SimTK::Gray).setLineThickness(2));
    for (std::size_t k = 1; k <= frame && k < run->joints.size(); ++k)
      out.push_back(SimTK::DecorativeLine(toSimTK(run->joints[k - 1].back()), toSimTK(run->joints[k].back()))
                        .setColor(colour * 0.6 + SimTK::Vec3(0.4)).setLineThickness(2));
    if (run->dim == 1) {  // the mass on its rail
      out.push_back(SimTK::DecorativeBrick(SimTK::Vec3(0.05, 0.05, 0.05) * scale).setTransform(toSimTK(joints[0])).setColor(colour));
      return;
    }
    for (std::size_t j = 1; j < joints.size(); ++j) {
      const SimTK::Vec3 a = toSimTK(joints[j - 1]), b = toSimTK(joints[j]);
      const SimTK::Vec3 d = b - a;
      const double length = d.norm();
      if (length < 1e-9) continue;
      // A cylinder's axis is its y axis: turn y onto the link.
      const SimTK::Transform X(SimTK::Rotation(SimTK::UnitVec3(d), SimTK::YAxis), (a + b) / 2);
      out.push_back(SimTK::DecorativeCylinder(0.025 * scale, length / 2).setTransform(X).setColor(colour));
    }
    for (std::size_t j = 0; j + 1 < joints.size(); ++j)
      out.push_back(SimTK::DecorativeSphere(0.04 * scale).setTransform(toSimTK(joints[j])).setColor(SimTK::Vec3(0.25)));
    out.push_back(SimTK::DecorativeSphere(0.05 * scale).setTransform(toSimTK(joints.back())).setColor(colour));
  }
};

enum MenuItem { kReplay = 1, kNext, kPrevious, kQuit };

/// The menu item a key stands for: r replay, n or -> next, p or <- previous, q or Esc quit (0: none).
int keyItem(unsigned key) {
  using Key = SimTK::Visualizer::InputListener;
  switch (key) {
    case 'r': case 'R': return kReplay;
    case 'n': case 'N': case Key::KeyRightArrow: return kNext;
    case 'p': case 'P': case Key::KeyLeftArrow: return kPrevious;
    case 'q': case 'Q': case Key::KeyEsc: return kQuit;
    default: return 0;
  }
}

/// Adds the "Runs" menu once the visualizer is idle. Its program draws the menu list without the
/// scene lock while its listener thread appends a new menu under it (simbody-visualizer.cpp,
/// redrawDisplay and DefineMenu, 3.6 and 3.7): a menu defined while the window is being drawn can
/// crash it (about one start in two under Xvfb). The first frame is drawn, then the menu waits
/// until that drawing is over; nothing else is sent meanwhile.
void addRunsMenu(SimTK::Visualizer& viz) {
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  SimTK::Array_<std::pair<SimTK::String, int>> items;
  items.push_back({"Replay this run (r)", kReplay});
  items.push_back({"Next run (n)", kNext});
  items.push_back({"Previous run (p)", kPrevious});
  items.push_back({"Quit (q)", kQuit});
  viz.addMenu("Runs", 1, items);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
}

}  // namespace

namespace {

/// The simbody-visualizer process a Visualizer just started: the one child of this process
/// with that name that `known` does not hold yet (0 if none is found). Simbody keeps its pid
/// to itself; it is needed to tell a crash from a window the user closed.
pid_t newVisualizerChild(const std::vector<pid_t>& known) {
  std::error_code ec;
  for (const auto& task : fs::directory_iterator("/proc/self/task", ec)) {
    std::ifstream children(task.path() / "children");
    for (long pid = 0; children >> pid;) {
      std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
      std::string name;
      std::getline(comm, name);
      if (name.rfind("simbody-visuali", 0) == 0 && std::find(known.begin(), known.end(), pid) == known.end())
        return static_cast<pid_t>(pid);
    }
  }
  return 0;
}

/// How a visualizer process ended, once its pipe broke.
struct VisualizerEnd {
  bool crashed = false;  // killed by a signal (its own fault), not closed
  std::string how;       // "simbody-visualizer was killed by signal 11, Segmentation fault", ...
};

/// Waits (briefly: its end of the pipe is closed, so it has ended or is ending) for the
/// visualizer process `pid` and says how it ended.
VisualizerEnd visualizerEnd(pid_t pid) {
  if (pid <= 0) return {false, "simbody-visualizer is gone"};
  int status = 0;
  pid_t r = 0;
  for (int i = 0; i < 200 && (r = ::waitpid(pid, &status, WNOHANG)) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (r != pid) return {false, "simbody-visualizer is gone"};
  if (WIFSIGNALED(status))
    return {true, "simbody-visualizer was killed by signal " + std::to_string(WTERMSIG(status)) + ", " +
                      ::strsignal(WTERMSIG(status))};
  return {false, "simbody-visualizer exited with status " + std::to_string(WEXITSTATUS(status)) +
                     ": the window was closed or its display went away"};
}

/// One visualizer window with osclab's drawing in it. A window whose program has ended is
/// abandoned, never destroyed: Simbody's destructor would write to the dead pipe and throw.
struct Window {
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter{system};
  ArmDrawing* drawing = new ArmDrawing;  // the visualizer owns it
  SimTK::Visualizer::InputSilo* silo = new SimTK::Visualizer::InputSilo;  // the visualizer owns it
  std::unique_ptr<SimTK::Visualizer> viz;
  SimTK::State state;
  pid_t pid = 0;

  Window(const std::vector<ViewRun>& runs, const std::vector<pid_t>& earlier) {
    const SimTK::Array_<SimTK::String> searchPath(1, SimTK::String(visualizerFolder()));
    viz = std::make_unique<SimTK::Visualizer>(system, searchPath);
    pid = newVisualizerChild(earlier);
    viz->setShutdownWhenDestructed(true);
    viz->setBackgroundType(SimTK::Visualizer::SolidColor);
    viz->setBackgroundColor(SimTK::White);
    viz->setShowShadows(false);
    viz->setShowFrameRate(false);
    viz->setShowSimTime(true);
    viz->setWindowTitle("osclab --view");
    viz->addDecorationGenerator(drawing);
    viz->addInputListener(silo);
    state = system.realizeTopology();
    system.realize(state, SimTK::Stage::Position);
    drawing->run = &runs.front();
    viz->drawFrameNow(state);
    addRunsMenu(*viz);
  }

  /// What the menu or the keys asked for since the last look (0: nothing).
  int pick() {
    int menu = 0, item = 0, last = 0;
    while (silo->takeMenuPick(menu, item))
      if (menu == 1) last = item;
    unsigned key = 0, modifiers = 0;
    while (silo->takeKeyHit(key, modifiers))
      if (const int k = keyItem(key)) last = k;
    return last;
  }

  /// Faces the run: planar runs face the x-y plane from +z (placePlanarCamera), spatial ones
  /// look on from the front and above, z up (placeSpatialCamera). Either is logged: tests
  /// project the arm through it. Simbody's visualizer clips everything nearer than 1 m by
  /// default, which hid most of an arm the size of a UR5e: the near plane is 1 cm here.
  void placeCamera(const ViewRun& run, std::ostream& log) {
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
    auto include = [&](const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
    for (const auto& frame : run.joints)
      for (const Vec3& p : frame) include(p);
    for (const Vec3& p : run.targets) include(p);
    for (const Vec3& p : run.desired) include(p);
    if (run.dim == 3) include(Vec3::Zero());  // the base, where the ground's axes are drawn
    viz->setCameraFieldOfView(kFieldOfView);
    viz->setCameraClippingPlanes(0.01, 1000);
    if (run.dim == 3) return placeSpatialCamera(lo, hi, log);
    placePlanarCamera(lo, hi, log);
  }

  /// From +z onto the x-y plane, centred on the box [lo, hi]; the window is wider than tall, so
  /// the height (with 15 % margin) decides the distance.
  void placePlanarCamera(const Vec3& lo, const Vec3& hi, std::ostream& log) {
    drawing->scale = std::max({hi(0) - lo(0), hi(1) - lo(1), 0.2}) / 2;
    const double cx = (lo(0) + hi(0)) / 2, cy = (lo(1) + hi(1)) / 2;
    const double distance =
        1.15 * std::max(hi(1) - lo(1), (hi(0) - lo(0)) * 0.75) / 2 / std::tan(kFieldOfView / 2) + 0.1;
    viz->setCameraTransform(SimTK::Transform(SimTK::Vec3(cx, cy, distance)));
    log << "camera: centre (" << cx << ", " << cy << "), distance " << distance << " m, field of view " << kFieldOfView
        << " rad\n";
  }

  /// Looks at the centre c of the box [lo, hi] from azimuth -70 degrees about z and 20 degrees
  /// above the x-y plane (in front of an arm reaching along x, a little to its side), z up. The
  /// distance fits the sphere around the box, radius r, in the vertical field of view with 10 %
  /// margin: d = 1.1 r / sin(fov / 2) (the horizontal field is wider).
  void placeSpatialCamera(const Vec3& lo, const Vec3& hi, std::ostream& log) {
    const Vec3 c = (lo + hi) / 2;
    const double r = std::max((hi - lo).norm() / 2, 0.1);
    drawing->scale = std::max((hi - lo).maxCoeff(), 0.2) / 2;
    const double azimuth = -70 * SimTK::Pi / 180, elevation = 20 * SimTK::Pi / 180;
    const double d = 1.1 * r / std::sin(kFieldOfView / 2);
    const Vec3 eye = c + d * Vec3(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                                  std::sin(elevation));
    viz->setSystemUpDirection(SimTK::ZAxis);
    // The whole pose in one transform: the visualizer applies a camera transform at its next
    // frame but pointCameraAt at once, from the camera's old place, so the two do not compose.
    // The camera looks along its -z, its y up: z back towards the eye, y as near z up as can be.
    const SimTK::Rotation R(SimTK::UnitVec3(toSimTK(eye - c)), SimTK::ZAxis, SimTK::Vec3(0, 0, 1), SimTK::YAxis);
    viz->setCameraTransform(SimTK::Transform(R, toSimTK(eye)));
    log << "camera: from (" << eye(0) << ", " << eye(1) << ", " << eye(2) << ") at (" << c(0) << ", " << c(1) << ", "
        << c(2) << "), up z, field of view " << kFieldOfView << " rad\n";
  }

  /// Plays `run` in real time (or slowed down: frame k at its time over the speed), then holds
  /// its last pose a second. Returns what was picked meanwhile (0: nothing).
  int play(const ViewRun& run, const ViewOptions& options, const std::function<bool()>& stopped) {
    const auto start = std::chrono::steady_clock::now();
    int asked = 0;
    for (std::size_t k = 0; k < run.t.size() && !stopped(); ++k) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>((run.t[k] - run.t.front()) / options.speed));
      drawing->frame = k;
      state.setTime(run.t[k]);
      viz->drawFrameNow(state);
      if ((asked = pick()) != 0) return asked;
    }
    const auto hold = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (!asked && !stopped() && std::chrono::steady_clock::now() < hold) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      asked = pick();
    }
    return asked;
  }

  /// After the last run: waits for the menu or a key (replay, another run, quit) or Ctrl-C.
  int waitForPick(const std::function<bool()>& stopped) {
    int asked = 0;
    for (int k = 1; !(asked = pick()) && !stopped(); ++k) {
      // The held frame drawn again twice a second notices a window that went away (its pipe
      // breaks) instead of waiting for a pick that cannot come.
      if (k % 10 == 0) viz->drawFrameNow(state);
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return asked;
  }
};

/// The run shown after run `i` of `n` when `asked` was picked (kQuit: none).
std::size_t nextRun(std::size_t i, std::size_t n, int asked) {
  if (asked == kReplay) return i;
  if (asked == kPrevious) return (i + n - 1) % n;
  return (i + 1) % n;
}

constexpr int kMostReopenings = 3;  // a visualizer that keeps crashing is reported, not reopened forever

}  // namespace

void viewRuns(const std::vector<ViewRun>& runs, const ViewOptions& options, std::ostream& log) {
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display)
    throw ViewUnavailable("--view: no display (DISPLAY is not set), so no window can open; on a desktop run it "
                          "there, or over ssh with -X");
  if (runs.empty()) {
    log << "view: nothing to show (nothing was simulated)\n";
    return;
  }
  // A window closed (or a visualizer that died) is a write error on its pipe, handled below,
  // never SIGPIPE ending osclab.
  ::signal(SIGPIPE, SIG_IGN);
  const auto stopped = [&] { return options.stop && options.stop(); };
  std::vector<pid_t> ended;  // the visualizer processes that have ended
  Window* window = new Window(runs, ended);  // never deleted once its program ended (see Window)
  std::size_t i = 0;
  bool playedAll = false;
  while (!stopped()) {
    try {
      const ViewRun& run = runs[i];
      window->drawing->run = &run;
      window->drawing->colour = kColours[i % (sizeof kColours / sizeof *kColours)];
      window->placeCamera(run, log);
      log << "view: playing " << run.title << " (" << i + 1 << "/" << runs.size() << ")"
          << (run.diverged.empty() ? "" : ", diverged: " + run.diverged) << "\n";
      log.flush();
      int asked = window->play(run, options, stopped);
      if (asked == kQuit) break;
      if (i + 1 == runs.size() && !asked) playedAll = true;
      if (playedAll && options.once) break;
      if (playedAll && !asked && !stopped()) {
        log << "view: every run was shown; pick Runs > Replay, Next, Previous or Quit in the window, press r, n, p "
               "or q there, or Ctrl-C here\n";
        log.flush();
        if ((asked = window->waitForPick(stopped)) == kQuit) break;
      }
      i = nextRun(i, runs.size(), asked);
    } catch (const SimTK::Exception::Base&) {
      // The pipe broke: the window was closed, its display went away, or simbody-visualizer
      // crashed (a known fault of that program, seen about once in 20 starts under load on a
      // virtual display). A crash reopens the window on the same run; anything else ends the view.
      const VisualizerEnd end = visualizerEnd(window->pid);
      ended.push_back(window->pid);
      if (!end.crashed) {
        log << "view: the window closed (" << end.how << "); the view ends\n";
        return;
      }
      if (static_cast<int>(ended.size()) > kMostReopenings)
        throw std::runtime_error("the window crashed " + std::to_string(ended.size()) + " times (last: " + end.how +
                                 "); not reopened again");
      log << "view: the window crashed (" << end.how << "); reopening it\n";
      log.flush();
      window = new Window(runs, ended);
    }
  }
  delete window;  // alive: closed as usual (Simbody shuts its program down)
}

}  // namespace osclab
