// Experiment runs in forked workers, and judging checks from their outcomes (see runner.hpp).
#include "grader/lab/runner.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <new>
#include <set>

#include "grader/sandbox/interrupt.hpp"
#include "grader/sandbox/student_state.hpp"
#include "grader/sandbox/worker.hpp"
#include "lua_bindings/bindings.hpp"
#include "lua_bindings/matrix.hpp"
#include "lua_bindings/osclab_lua.hpp"
#include "report/animation.hpp"

extern "C" {
#include <lauxlib.h>
}

namespace osclab::grader {

namespace {

// Where a worker is, in a page it shares with the process that forked it (MAP_SHARED), so that
// when the worker is killed (timer, signal) that process knows whose code was running: a call
// into the solution (or its loading), or the lab's own code, and how much Lua the lab ran.
struct RunProbe {
  std::atomic<int> inStudent{0};
  std::atomic<std::uint64_t> labTicks{0};  // count-hook calls on the lab's state (kLabHookInterval each)
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the probe is shared between processes");

constexpr int kLabHookInterval = 100000;
RunProbe* g_probe = nullptr;      // in a worker: its run's probe
std::string g_labLoopMessage;     // in a worker: what labBudgetHook raises (labLoopMessage)

// The same message whichever stops a looping lab first, the instruction budget or the timer
// (which one does depends on the load; the reason must not).
std::string labLoopMessage(const std::string& labDisplay, const std::string& experiment, double seconds) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", seconds);
  return labDisplay + ": experiment '" + experiment + "' did not finish: the lab's own code ran more than 2e9 " +
         "instructions or " + buf + " s (an endless loop in the lab?)";
}

// The lab's own instructions in a worker (the solution's state is another lua_State, not hooked).
void labBudgetHook(lua_State* L, lua_Debug*) {
  if (!g_probe) return;
  const std::uint64_t ticks = g_probe->labTicks.fetch_add(1) + 1;
  if (double(ticks) * kLabHookInterval > kLabInstructions) {
    lua_pushstring(L, g_labLoopMessage.c_str());  // no position: the timer's message has none either
    lua_error(L);
  }
}

// Whether a worker stopped by its timer was looping in the lab's own Lua code: it had run at
// least a twentieth of kLabInstructions there (a lab's normal experiment code runs far less;
// the time of a simulation is spent in the engine and the solution's controller).
bool labWasLooping(const RunProbe& p) { return double(p.labTicks.load()) * kLabHookInterval >= kLabInstructions / 20; }

// Signals that only come from outside the worker (a user, an administrator, the OOM killer, a
// file-size limit the worker does not set): never the solution's doing.
bool killedFromOutside(int sig) {
  return sig == SIGKILL || sig == SIGTERM || sig == SIGINT || sig == SIGHUP || sig == SIGQUIT || sig == SIGXFSZ ||
         sig == SIGPIPE || sig == SIGUSR1 || sig == SIGUSR2 || sig == SIGALRM;
}

// What the lab's `student` table calls: the solution in its sandbox. The proxy remembers the
// last error the sandbox reported, so that a failed experiment can be blamed on the student's
// file and line even when the error passed through the bindings (a Lua controller) on its way.
struct StudentProxy {
  StudentState* state = nullptr;
  bool failed = false;
  std::int64_t caughtAtFailure = 0;  // caughtErrors(lab state) when the call failed
  std::string lastError, lastKind, lastFunction;
  std::string display;  // the solution's file name, for messages that lack it (a timeout)
  RunProbe* probe = nullptr;
  int returnedRef = LUA_NOREF;  // lab registry: a weak-keyed set of the tables and userdata it returned
};

// What a value is, as a student would say it: "a table", "nothing (nil)", "a 3x2 matrix".
std::string describeValue(lua_State* L, int idx) {
  if (lua::MatrixData* v = lua::testVector(L, idx))
    return "a vector of " + std::to_string(v->rows) + (v->rows == 1 ? " value" : " values");
  if (lua::MatrixData* m = lua::testMatrix(L, idx))
    return "a " + std::to_string(m->rows) + "x" + std::to_string(m->cols) + " matrix";
  switch (lua_type(L, idx)) {
    case LUA_TNIL: return "nothing (nil)";
    case LUA_TTABLE: return "a table";
    case LUA_TNUMBER: return "a number";
    case LUA_TBOOLEAN: return std::string("a boolean (") + (lua_toboolean(L, idx) ? "true" : "false") + ")";
    case LUA_TSTRING: return "a string";
    default: return std::string("a ") + luaL_typename(L, idx);
  }
}

// Whether the value at idx is of the declared kind (StudentFunction::result). A vector may also
// be an n x 1 matrix or a list of numbers, as everywhere in the API (lua::toVector).
bool ofKind(lua_State* L, int idx, const std::string& kind) {
  if (kind == "vector") {
    Vec v;
    std::string ignored;
    return lua::toVector(L, idx, v, ignored);
  }
  if (kind == "matrix") return lua::testMatrix(L, idx) != nullptr;
  if (kind == "number") return lua_type(L, idx) == LUA_TNUMBER;
  if (kind == "table") return lua_type(L, idx) == LUA_TTABLE;
  if (kind == "boolean") return lua_type(L, idx) == LUA_TBOOLEAN;
  if (kind == "string") return lua_type(L, idx) == LUA_TSTRING;
  return true;
}

const char* kindHint(const std::string& kind) {
  if (kind == "vector") return "build one with vec{...}";
  if (kind == "matrix") return "build one with mat{...}";
  if (kind == "table") return "a table of named fields, { name = value, ... }";
  return "";
}

// Notes the value on top (what a call into the solution returned) as the solution's, when it
// has an identity (a table or a userdata) by which a later refusal can be traced back to it.
void rememberReturned(lua_State* L, const StudentProxy& proxy) {
  const int t = lua_type(L, -1);
  if (proxy.returnedRef == LUA_NOREF || (t != LUA_TTABLE && t != LUA_TUSERDATA)) return;
  lua_rawgeti(L, LUA_REGISTRYINDEX, proxy.returnedRef);
  lua_pushvalue(L, -2);
  lua_pushboolean(L, 1);
  lua_rawset(L, -3);
  lua_pop(L, 1);
}

int callStudentFunction(lua_State* L);

// Whether the value at idx is one of the closures of pushStudentTable for this proxy.
bool isProxyFunction(lua_State* L, int idx, const StudentProxy& proxy) {
  if (lua_tocfunction(L, idx) != callStudentFunction || !lua_getupvalue(L, idx, 1)) return false;
  const bool ours = lua_touserdata(L, -1) == &proxy;
  lua_pop(L, 1);
  return ours;
}

int callStudentFunction(lua_State* L) {
  auto* proxy = static_cast<StudentProxy*>(lua_touserdata(L, lua_upvalueindex(1)));
  const char* name = lua_tostring(L, lua_upvalueindex(2));
  const StudentFunction* declared = static_cast<const StudentFunction*>(lua_touserdata(L, lua_upvalueindex(3)));
  const int nargs = lua_gettop(L);
  bool failed = false;
  if (proxy->probe) proxy->probe->inStudent = 1;
  try {
    proxy->state->call(L, name, nargs);
    if (declared && !declared->result.empty() && !ofKind(L, -1, declared->result)) {
      // The lab would fail on it somewhere inside its own code: say it here, as the student's.
      const std::string where = proxy->state->definedAt(name);
      const std::string what = "a " + declared->result;
      std::string hint = kindHint(declared->result);
      throw StudentError(StudentError::Kind::BadResult,
                         std::string(name) + " (" + (where.empty() ? proxy->display : where) + ") returned " +
                             describeValue(L, -1) + "; expected " + what +
                             (declared->returns.empty() ? "" : " (" + declared->returns + ")") +
                             (hint[0] ? std::string(": ") + hint : std::string()));
    }
  } catch (const StudentError& e) {
    proxy->lastError = e.what();
    proxy->lastKind = e.kindName();
    failed = true;
  } catch (const std::exception& e) {
    proxy->lastError = e.what();
    proxy->lastKind = "error";
    failed = true;
  }
  if (proxy->probe) proxy->probe->inStudent = 0;
  if (failed) {
    proxy->lastFunction = name;
    proxy->caughtAtFailure = caughtErrors(L);
    if (proxy->lastError.find(proxy->display) == std::string::npos)
      proxy->lastError += std::string(" (in ") + name + " of " + proxy->display + ")";
    // Past the catch blocks: no C++ object of this frame is alive when lua_error jumps.
    proxy->failed = true;
    lua_settop(L, 0);
    lua_pushstring(L, proxy->lastError.c_str());
    return lua_error(L);
  }
  rememberReturned(L, *proxy);
  return 1;
}

int studentHas(lua_State* L) {
  auto* proxy = static_cast<StudentProxy*>(lua_touserdata(L, lua_upvalueindex(1)));
  const char* name = luaL_checkstring(L, 1);
  bool has = false;
  try {
    has = proxy->state->has(name);
  } catch (...) {
    has = false;
  }
  lua_pushboolean(L, has);
  return 1;
}

int studentUndeclared(lua_State* L) {
  // __index of the student table: the lab read a function it did not declare.
  const char* key = lua_type(L, 2) == LUA_TSTRING ? lua_tostring(L, 2) : luaL_typename(L, 2);
  const char* declared = lua_tostring(L, lua_upvalueindex(1));
  return luaL_error(L, "student.%s: the lab does not declare a function '%s' in functions (declared: %s)",
                    key, key, declared);
}

void pushStudentTable(lua_State* L, const Lab& lab, StudentProxy* proxy, const Solution& solution) {
  lua_newtable(L);  // the set of returned values, weak keys: it keeps none of them alive
  lua_createtable(L, 0, 1);
  lua_pushliteral(L, "k");
  lua_setfield(L, -2, "__mode");
  lua_setmetatable(L, -2);
  proxy->returnedRef = luaL_ref(L, LUA_REGISTRYINDEX);
  lua_newtable(L);
  std::string declared;
  for (const StudentFunction& f : lab.functions) {
    lua_pushlightuserdata(L, proxy);
    lua_pushstring(L, f.name.c_str());
    lua_pushlightuserdata(L, const_cast<StudentFunction*>(&f));
    lua_pushcclosure(L, callStudentFunction, 3);
    // A student function used as a controller is named in messages by its name and line.
    const std::string where = proxy->state->definedAt(f.name);
    lua::nameFunction(L, -1, f.name + " (" + (where.empty() ? solution.display : where) + ")");
    lua_setfield(L, -2, f.name.c_str());
    declared += (declared.empty() ? "" : ", ") + f.name;
  }
  lua_pushlightuserdata(L, proxy);
  lua_pushcclosure(L, studentHas, 1);
  lua_setfield(L, -2, "has");
  lua_pushstring(L, solution.display.c_str());
  lua_setfield(L, -2, "file");
  lua_newtable(L);
  lua_pushstring(L, declared.c_str());
  lua_pushcclosure(L, studentUndeclared, 1);
  lua_setfield(L, -2, "__index");
  lua_setmetatable(L, -2);
}

// Whose mistake the error that ended a run is, from where it came from (docs/grading.md, "Whose
// fault"), never from its text: the solution's when a call into it failed and no pcall of the
// lab's caught an error since (the proxy saw the failure), or when a binding refused a value
// that the solution's code returned -- the torques of a student function used as a controller,
// or a table or vector a call into the solution handed back (lua::pushRefusal: by identity).
// Anything else is the lab's own code, or a binding refusing a value the lab made.
bool solutionRaised(lua_State* L, const StudentProxy& proxy) {
  return proxy.failed && caughtErrors(L) == proxy.caughtAtFailure;
}

bool returnedBySolution(lua_State* L, int idx, const StudentProxy& proxy) {
  idx = lua_absindex(L, idx);
  const int t = lua_type(L, idx);
  if (proxy.returnedRef == LUA_NOREF || (t != LUA_TTABLE && t != LUA_TUSERDATA)) return false;
  lua_rawgeti(L, LUA_REGISTRYINDEX, proxy.returnedRef);
  lua_pushvalue(L, idx);
  const bool theirs = lua_rawget(L, -2) != LUA_TNIL;
  lua_pop(L, 2);
  return theirs;
}

bool solutionsValueRefused(lua_State* L, const StudentProxy& proxy) {
  lua::pushRefusal(L);  // the value, the other operand refused with it, the function that returned it
  const bool theirs = isProxyFunction(L, -1, proxy) || returnedBySolution(L, -3, proxy) ||
                      returnedBySolution(L, -2, proxy);
  lua_pop(L, 3);
  return theirs;
}

// A failed run's kind and whose fault it is. The sandbox's "overloaded" (its hang guard fired
// before the CPU-time limit) is the machine's, never the solution's: a grader error, not graded.
void markFailure(Json& out, const std::string& kind, bool solutionsFault) {
  const bool overloaded = kind == "overloaded";
  out["kind"] = overloaded ? "grader error" : kind;
  out["student"] = solutionsFault && !overloaded;
}

std::string firstPart(const std::string& error, std::string* traceback) {
  const auto pos = error.find("\nstack traceback:");
  if (pos == std::string::npos) return error;
  if (traceback) *traceback = error.substr(pos + 1);
  return error.substr(0, pos);
}

// "labs/x.lua:12: my.lua:5: boom" -> "my.lua:5: boom" when the lab's position only says where
// the lab called the student's code.
std::string stripLabPosition(const std::string& message, const std::string& labDisplay) {
  if (message.rfind(labDisplay + ":", 0) != 0) return message;
  std::size_t p = labDisplay.size() + 1;
  while (p < message.size() && std::isdigit(static_cast<unsigned char>(message[p]))) ++p;
  if (p < message.size() && message[p] == ':') {
    ++p;
    while (p < message.size() && message[p] == ' ') ++p;
    return message.substr(p);
  }
  return message;
}

std::string signalName(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV, a segmentation fault";
    case SIGABRT: return "SIGABRT, an abort";
    case SIGKILL: return "SIGKILL";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGXCPU: return "SIGXCPU, the CPU-time limit";
    default: return "signal " + std::to_string(sig);
  }
}

}  // namespace

Json RunRecord::toJson() const {
  return Json{{"ok", ok},           {"outcome", outcome},     {"error", error},
              {"kind", kind},       {"student", studentFault}, {"traceback", traceback},
              {"printed", printed}, {"seconds", seconds}, {"animation", animation}};
}

RunRecord RunRecord::fromJson(const Json& j) {
  RunRecord r;
  r.ok = j.value("ok", false);
  if (j.contains("outcome")) r.outcome = j["outcome"];
  r.error = j.value("error", "");
  r.kind = j.value("kind", "");
  r.studentFault = j.value("student", false);
  r.traceback = j.value("traceback", "");
  r.printed = j.value("printed", "");
  r.seconds = j.value("seconds", 0.0);
  if (j.contains("animation")) r.animation = j["animation"];
  return r;
}

const Json* RunRecord::rowSummary() const {
  if (!ok || !outcome.is_object()) return nullptr;
  if (outcome.contains("$result")) return &outcome;
  auto it = outcome.find("result");
  if (it != outcome.end() && it->is_object() && it->contains("$result")) return &*it;
  return nullptr;
}

namespace {

RunRecord interruptedRecord(const RunKey& key) {
  RunRecord r;
  r.kind = "interrupted";
  r.error = std::string("the run of experiment '") + key.name + "' was stopped: grading was interrupted (" +
            interruptSignalName(interruptSignal()) + ")";
  return r;
}

// A page shared with the workers forked while it lives.
struct SharedProbe {
  RunProbe* probe = nullptr;
  SharedProbe() {
    void* p = ::mmap(nullptr, sizeof(RunProbe), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (p != MAP_FAILED) probe = new (p) RunProbe();
  }
  ~SharedProbe() {
    if (probe) {
      probe->~RunProbe();
      ::munmap(probe, sizeof(RunProbe));
    }
  }
  SharedProbe(const SharedProbe&) = delete;
  SharedProbe& operator=(const SharedProbe&) = delete;
};

}  // namespace

namespace {

// The `run` table an experiment's run function gets: its name, whether to plot, whether it is
// graded, whose solution runs.
void pushRunTable(lua_State* L, const RunKey& key, const Solution& solution, const RunOptions& options) {
  lua_createtable(L, 0, 4);
  lua_pushstring(L, key.name.c_str());
  lua_setfield(L, -2, "name");
  lua_pushboolean(L, options.plots);
  lua_setfield(L, -2, "plots");
  lua_pushboolean(L, options.grading);
  lua_setfield(L, -2, "grading");
  lua_pushstring(L, solution.reference ? "reference" : "student");
  lua_setfield(L, -2, "solution");
}

// The run function raised `error`: who is to blame, and what to say, into `out`.
void describeRunError(lua_State* L, const std::string& error, const StudentProxy& proxy, const Solution& solution,
                      const std::string& labDisplay, Json& out) {
  std::string traceback;
  const std::string raw = firstPart(error, &traceback);
  std::string message = stripLabPosition(raw, labDisplay);
  if (solutionRaised(L, proxy)) {
    // The solution failed inside a call: blame it, keeping what the lab or bindings added.
    if (message.find(proxy.lastError) == std::string::npos) message = proxy.lastError;
    // The bindings name a C closure by its (absent) source; the student knows it by name.
    const std::string anonymous = "'function defined at [C]:-1'";
    if (auto p = message.find(anonymous); p != std::string::npos)
      message.replace(p, anonymous.size(), "'" + proxy.lastFunction + "'");
    markFailure(out, proxy.lastKind, !solution.reference);
  } else {
    // The lab's own code failed (or its bindings, on the lab's values): a grader fault,
    // unless a binding refused a value the solution returned (the lab passed it on).
    const bool student = !solution.reference && solutionsValueRefused(L, proxy);
    if (!student) message = raw;  // the lab's own error: where in the lab it is
    out["kind"] = student ? "error" : "lab error";
    out["student"] = student;
    out["traceback"] = traceback;
  }
  out["error"] = message;
}

// Loads the solution into the sandbox (the probe says the worker is in the solution's code
// meanwhile). False, with what failed in `out`, when it does not load.
bool loadSolution(StudentState& state, const Solution& solution, RunProbe* probe, Json& out) {
  if (probe) probe->inStudent = 1;
  try {
    if (solution.source)
      state.loadSource(*solution.source, solution.display);
    else
      state.load(solution.path, solution.display);
    if (probe) probe->inStudent = 0;
    return true;
  } catch (const StudentError& e) {
    markFailure(out, e.kindName(), !solution.reference);  // the reference failing to load is the lab's problem
    out["error"] = e.what();
    out["printed"] = state.takeOutput();
    return false;
  }
}

// What a run's worker does (in the forked process): load the solution into a sandbox, call the
// experiment's run function with it under the lab's instruction budget, and answer with the
// outcome (or what failed) as JSON.
std::string runInWorker(const Lab& lab, const RunKey& key, const Solution& solution, const RunOptions& options,
                        RunProbe* probe, double runSeconds) {
  const Experiment& exp = lab.experiments[static_cast<std::size_t>(key.experiment)];
  const std::string labDisplay = displayPath(lab.path());
  lua_State* L = lab.L();
  lua_settop(L, 0);
  g_probe = probe;
  if (!options.outputDirectory.empty()) lua::setOutputDirectory(L, options.outputDirectory);
  const SandboxLimits limits = SandboxLimits::forLab(lab.limits.callSeconds, runSeconds,
                                                     static_cast<std::size_t>(lab.limits.memoryMb * 1024 * 1024));
  StudentState state(limits);
  // Contexts copied into the student's state need their metatable there (until openMatrices,
  // which the sandbox calls, registers it itself).
  if (luaL_getmetatable(state.state(), "osclab.Context") == LUA_TNIL) lua::registerContext(state.state());
  lua_settop(state.state(), 0);
  Json out{{"ok", false}};
  // The report's copy of every simulation (in this worker only: it is a fork).
  report::Capture capture;
  if (options.animate)
    lua::setSimulationObserver([&capture](const lua::LuaResult& r) { capture.add(r.plant, r.result, r.label); });
  auto answer = [&](Json& j) {
    if (options.animate) j["animation"] = capture.take();
    return dumpJson(j);
  };
  if (!loadSolution(state, solution, probe, out)) return dumpJson(out);
  StudentProxy proxy;
  proxy.state = &state;
  proxy.display = solution.display;
  proxy.probe = probe;
  g_labLoopMessage = labLoopMessage(labDisplay, exp.name, exp.seconds > 0 ? exp.seconds : lab.limits.seconds);
  lua_sethook(L, labBudgetHook, LUA_MASKCOUNT, kLabHookInterval);
  lua_rawgeti(L, LUA_REGISTRYINDEX, exp.runRef);
  pushStudentTable(L, lab, &proxy, solution);
  pushJson(L, key.params);
  pushRunTable(L, key, solution, options);
  std::string error;
  lua::clearRefusal(L);
  const bool ok = protectedCall(L, 3, 1, error);
  out["printed"] = state.takeOutput();
  if (!ok) {
    describeRunError(L, error, proxy, solution, labDisplay, out);
    return answer(out);
  }
  try {
    out["outcome"] = toJson(L, -1, "outcome");
  } catch (const std::exception& e) {
    out["kind"] = "lab error";
    out["error"] = labDisplay + ": experiment '" + exp.name + "' returned a bad outcome: " + e.what();
    return answer(out);
  }
  out["ok"] = true;
  lua_settop(L, 0);
  return answer(out);
}

// The worker's limits for a run: its CPU time, and what it may write.
WorkerLimits workerLimitsFor(const RunOptions& options, double runSeconds) {
  WorkerLimits wl = WorkerLimits::forCpuSeconds(runSeconds);
  wl.forbidWritesAndProcesses = !options.allowWrites;
  if (options.allowWrites) {
    // Plots, CSVs, GIFs: up to 1 GiB, never above the file-size limit osclab runs under (root
    // could raise it), so that a write the user's limit refuses fails as a write error.
    wl.maxFileBytes = std::size_t(1) << 30;
    rlimit fsize{};
    if (::getrlimit(RLIMIT_FSIZE, &fsize) == 0 && fsize.rlim_cur != RLIM_INFINITY)
      wl.maxFileBytes = std::min<std::size_t>(wl.maxFileBytes, static_cast<std::size_t>(fsize.rlim_cur));
  }
  wl.silenceStdio = options.quiet;
  // The report's copy travels beside the outcome: room for it on top of the outcome's own, so
  // that keeping it can never make a run's answer too large.
  if (options.animate) wl.maxOutputBytes += 2 * report::kCaptureBudgetBytes;
  return wl;
}

// A worker stopped by a time limit: the lab's loop, the machine's load (the wall-clock guard
// first), or the solution's CPU time (false: the solution's failure).
bool timedOutRecord(const WorkerOutcome& w, const WorkerLimits& wl, const RunProbe* probe, bool inStudent,
                    const std::string& who, const std::string& labDisplay, const std::string& experiment,
                    RunRecord& r) {
  char buf[64];
  const double limit = w.cpuLimit ? wl.cpuSeconds : wl.wallSeconds;
  std::snprintf(buf, sizeof buf, "%g", limit);
  if (!inStudent && probe && labWasLooping(*probe)) {
    r.kind = "lab error";
    // The CPU-time limit, whether it or the wall-clock guard (kWallGuardFactor times as long,
    // and first on a loaded machine) stopped the worker: the reason must not depend on load.
    r.error = labLoopMessage(labDisplay, experiment, wl.cpuSeconds);
    return true;
  }
  if (!w.cpuLimit) {
    // The kill timer (kWallGuardFactor times the CPU-time limit) before the CPU-time limit:
    // the worker got too little CPU, which is the machine's doing (solutions cannot block).
    char cpu[64];
    std::snprintf(cpu, sizeof cpu, "%g", wl.cpuSeconds);
    r.kind = "grader error";
    r.error = who + " of experiment '" + experiment + "' did not finish within " + buf +
              " s of wall-clock time (the hang guard) before its CPU-time limit of " + cpu +
              " s: the machine was overloaded (or the grader hung)";
    return true;
  }
  r.kind = "timeout";
  r.error = who + " of experiment '" + experiment + "' used more than " + buf +
            " s of CPU time (the run's CPU-time limit) and was stopped";
  return false;
}

// A worker that died: killed from outside or outside the solution's code (the grader's
// problem), or in the solution's code (false: the solution's failure).
bool crashedRecord(const WorkerOutcome& w, bool inStudent, const std::string& who, const std::string& experiment,
                   RunRecord& r) {
  if ((w.signal != 0 && killedFromOutside(w.signal)) || !inStudent) {
    r.kind = "grader error";
    r.error = "the worker process of experiment '" + experiment + "' " +
              (w.signal != 0 && killedFromOutside(w.signal)
                   ? "was killed from outside (" + signalName(w.signal) + ")"
                   : "died outside the solution's code, in the lab's or the grader's (" +
                         (w.signal != 0 ? signalName(w.signal) : w.message) + ")");
    return true;
  }
  r.kind = "crashed";
  r.error = who + " of experiment '" + experiment + "' crashed the worker process (" + signalName(w.signal) +
            "); only this experiment's checks are affected";
  return false;
}

// What the worker's outcome `w` says about the run, beside where it stopped (`inStudent`: in
// the solution's code) and whose solution it ran. Returns true when the record is final (a
// grader or lab fault, or the worker's own answer); false when it is the solution's failure,
// to be marked as such by the caller.
bool recordOfOutcome(const WorkerOutcome& w, const WorkerLimits& wl, const RunProbe* probe, bool inStudent,
                     const std::string& who, const std::string& labDisplay, const std::string& experiment,
                     RunRecord& r) {
  switch (w.status) {
    case WorkerOutcome::Status::Ok: {
      Json j = Json::parse(w.payload, nullptr, false);
      if (j.is_discarded()) {
        r.kind = "grader error";
        r.error = "the worker's answer could not be read";
        return true;
      }
      double secs = r.seconds;
      r = RunRecord::fromJson(j);
      r.seconds = secs;
      return true;
    }
    case WorkerOutcome::Status::TimedOut:
      return timedOutRecord(w, wl, probe, inStudent, who, labDisplay, experiment, r);
    case WorkerOutcome::Status::Crashed:
      return crashedRecord(w, inStudent, who, experiment, r);
    case WorkerOutcome::Status::OutputTooLarge:
      r.kind = "output too large";
      r.error = who + " of experiment '" + experiment + "' produced an outcome larger than the limit";
      return false;
    case WorkerOutcome::Status::Failed:
      if (!w.studentError && !inStudent) {
        r.kind = "grader error";
        r.error = "the worker of experiment '" + experiment + "' failed: " + w.message;
        return true;
      }
      r.kind = "error";
      r.error = w.message;
      return false;
  }
  return false;
}

}  // namespace

RunRecord runExperiment(const Lab& lab, const RunKey& key, const Solution& solution, const RunOptions& options) {
  if (interruptSignal()) return interruptedRecord(key);
  const Experiment& exp = lab.experiments[static_cast<std::size_t>(key.experiment)];
  SharedProbe shared;
  RunProbe* probe = shared.probe;
  // The run's limit is CPU time (counted work: the lab's and the solution's), never wall time;
  // the kill timer is a hang guard far above it (docs/grading.md, "Determinism").
  const double runSeconds = exp.seconds > 0 ? exp.seconds : lab.limits.seconds;
  const WorkerLimits wl = workerLimitsFor(options, runSeconds);

  // A fork copies unflushed buffers; flush so the child cannot print them a second time.
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);

  RunRecord r;
  WorkerOutcome w;
  try {
    w = runIsolated([&] { return runInWorker(lab, key, solution, options, probe, runSeconds); }, wl);
  } catch (const std::exception& e) {
    r.kind = "grader error";
    r.error = std::string("could not start a worker process: ") + e.what();
    return r;
  }
  if (!w.ok() && interruptSignal()) return interruptedRecord(key);
  r.seconds = w.seconds;
  const std::string who = solution.reference ? "the reference solution's run" : "the run";
  const bool inStudent = probe && probe->inStudent.load() != 0;
  if (recordOfOutcome(w, wl, probe, inStudent, who, displayPath(lab.path()), exp.name, r)) return r;
  r.studentFault = !solution.reference;
  if (solution.reference) r.kind = "lab error";  // the reference failing is the lab's problem
  return r;
}

std::vector<const RunKey*> distinctRuns(const std::vector<RunKey>& keys) {
  std::vector<const RunKey*> out;
  std::set<std::string> seen;
  for (const RunKey& k : keys)
    if (seen.insert(k.key()).second) out.push_back(&k);
  return out;
}

std::map<std::string, RunRecord> runAll(const Lab& lab, const std::vector<RunKey>& keys,
                                        const Solution& solution, const RunOptions& options) {
  std::map<std::string, RunRecord> out;
  const std::vector<const RunKey*> distinct = distinctRuns(keys);
  for (std::size_t i = 0; i < distinct.size(); ++i) {
    if (options.onRun) options.onRun(*distinct[i], i, distinct.size());
    out[distinct[i]->key()] = runExperiment(lab, *distinct[i], solution, options);
  }
  return out;
}

int defaultJobs() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

namespace {

bool writeAllTo(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

RunRecord runTask(const Lab& lab, const RunTask& t, std::size_t index, std::size_t count) {
  if (interruptSignal()) return interruptedRecord(*t.key);
  if (t.options->onRun) t.options->onRun(*t.key, index, count);
  return runExperiment(lab, *t.key, *t.solution, *t.options);
}

}  // namespace

namespace {

using TaskCounter = std::atomic<std::size_t>;
static_assert(TaskCounter::is_always_lock_free, "the task counter is shared between processes");

// A helper lane: a forked process taking tasks from the shared counter; its records come back
// through `fd` once it has none left.
struct HelperLane {
  pid_t pid;
  int fd;
};

// In a helper lane's process: runs tasks until none are left, then sends {"<task index>": record}
// on `fd`, and exits.
[[noreturn]] void runHelperLane(const Lab& lab, const std::vector<RunTask>& tasks, TaskCounter* next, int fd,
                                const std::vector<HelperLane>& others, pid_t parent) {
  for (const HelperLane& o : others) ::close(o.fd);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // the grader died: so does its helper (and its worker)
  if (::getppid() != parent) std::_Exit(1);
  Json done = Json::object();
  for (std::size_t i; (i = next->fetch_add(1)) < tasks.size();)
    done[std::to_string(i)] = runTask(lab, tasks[i], i, tasks.size()).toJson();
  writeAllTo(fd, dumpJson(done));
  std::_Exit(0);
}

// Forks up to `lanes - 1` helper lanes (fewer if a pipe or fork fails: fewer lanes, same records).
std::vector<HelperLane> startHelperLanes(const Lab& lab, const std::vector<RunTask>& tasks, TaskCounter* next,
                                         int lanes) {
  std::vector<HelperLane> helpers;
  const pid_t parent = ::getpid();
  for (int h = 1; h < lanes; ++h) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) break;
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      break;
    }
    if (pid == 0) {
      ::close(fds[0]);
      runHelperLane(lab, tasks, next, fds[1], helpers, parent);
    }
    ::close(fds[1]);
    helpers.push_back(HelperLane{pid, fds[0]});
  }
  return helpers;
}

// Reads a helper lane's records (to its end of file), reaps it, and files the records it sent
// for tasks not yet recorded.
void collectHelperLane(const HelperLane& h, std::vector<RunRecord>& records, std::vector<bool>& got) {
  std::string data;
  char buf[65536];
  for (;;) {
    const ssize_t n = ::read(h.fd, buf, sizeof buf);
    if (n > 0)
      data.append(buf, static_cast<std::size_t>(n));
    else if (!(n < 0 && errno == EINTR))
      break;
  }
  ::close(h.fd);
  int status = 0;
  while (::waitpid(h.pid, &status, 0) < 0 && errno == EINTR) {
  }
  const Json j = Json::parse(data, nullptr, false);
  if (!j.is_object()) return;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::size_t i = std::stoul(it.key());
    if (i < records.size() && !got[i]) {
      records[i] = RunRecord::fromJson(it.value());
      got[i] = true;
    }
  }
}

}  // namespace

std::vector<RunRecord> runConcurrently(const Lab& lab, const std::vector<RunTask>& tasks, int jobs, int* lanesUsed) {
  std::vector<RunRecord> records(tasks.size());
  const int lanes = std::max(1, std::min<int>(jobs > 0 ? jobs : defaultJobs(), static_cast<int>(tasks.size())));
  if (lanesUsed) *lanesUsed = 1;
  auto sequential = [&] {
    for (std::size_t i = 0; i < tasks.size(); ++i) records[i] = runTask(lab, tasks[i], i, tasks.size());
    return records;
  };
  if (lanes == 1) return sequential();
  void* shared = ::mmap(nullptr, sizeof(TaskCounter), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (shared == MAP_FAILED) return sequential();  // one lane gives the same records
  TaskCounter* next = new (shared) TaskCounter(0);

  const std::vector<HelperLane> helpers = startHelperLanes(lab, tasks, next, lanes);
  if (lanesUsed) *lanesUsed = 1 + static_cast<int>(helpers.size());
  std::vector<bool> got(tasks.size(), false);
  for (std::size_t i; (i = next->fetch_add(1)) < tasks.size();) {
    records[i] = runTask(lab, tasks[i], i, tasks.size());
    got[i] = true;
  }
  // Our lane is done, so every run before the last one taken has been started: only now the
  // helpers' records (which may hold reference outcomes) come into this process.
  for (const HelperLane& h : helpers) collectHelperLane(h, records, got);
  next->~TaskCounter();
  ::munmap(shared, sizeof(TaskCounter));
  for (std::size_t i = 0; i < tasks.size(); ++i)
    if (!got[i] && interruptSignal()) {
      records[i] = interruptedRecord(*tasks[i].key);
    } else if (!got[i]) {
      records[i].kind = "grader error";
      records[i].error = "the process running experiment '" + tasks[i].key->name + "' stopped without an answer";
    }
  return records;
}

namespace {

// A check function is the lab's code, but it judges data a student's run produced: bound its
// work so an unlucky outcome cannot make the grader loop.
constexpr int kHookInterval = 100000;
int g_hookTicks = 0;

void checkBudgetHook(lua_State* L, lua_Debug*) {
  if (double(++g_hookTicks) * kHookInterval > kLabInstructions)
    luaL_error(L, "the check function ran more than 2e9 instructions (an endless loop in the lab?)");
}

}  // namespace

namespace {

// `s` followed by what the solution printed in the run (its first 2000 bytes).
std::string withPrinted(const RunRecord& student, std::string s) {
  if (!student.printed.empty()) {
    std::string p = student.printed.substr(0, 2000);
    s += "\nYour code printed:\n" + p + (student.printed.size() > 2000 ? "\n..." : "");
  }
  return s;
}

// `v` as a check the lab or the grader kept from being judged, for `reason`.
CheckVerdict notGraded(CheckVerdict v, const std::string& reason) {
  v.graderProblem = true;
  v.graderReason = reason;
  v.output = "Not graded: " + reason + ". This is a problem of the lab or the grader, not of your code (tell "
             "your instructor).";
  return v;
}

// Calls check `c`'s function on the outcomes, under its instruction budget, leaving its two
// results on the stack. False (with the error) when it raised one.
bool callCheck(lua_State* L, const Check& c, const RunRecord& student, const RunRecord* reference, std::string& error) {
  lua_settop(L, 0);
  // A fresh verdict log for osclab.expect.all.
  if (lua_getfield(L, LUA_REGISTRYINDEX, "osclab.expect_reset") == LUA_TFUNCTION) {
    std::string ignored;
    protectedCall(L, 0, 0, ignored);
  } else {
    lua_pop(L, 1);
  }
  lua_rawgeti(L, LUA_REGISTRYINDEX, c.checkRef);
  pushJson(L, student.outcome);
  if (reference && c.usesReference)
    pushJson(L, reference->outcome);
  else
    lua_pushnil(L);
  lua_rawgeti(L, LUA_REGISTRYINDEX, c.tableRef);
  g_hookTicks = 0;
  lua_sethook(L, checkBudgetHook, LUA_MASKCOUNT, kHookInterval);
  const bool ok = protectedCall(L, 3, 2, error);
  lua_sethook(L, nullptr, 0, 0);
  return ok;
}

// The check's verdict at stack index -2 as the fraction of its points (true 1, false 0, or a
// number in [0, 1]); what is wrong with it otherwise (empty when nothing is).
std::string verdictFraction(lua_State* L, double& fraction) {
  fraction = 0;
  if (lua_type(L, -2) == LUA_TBOOLEAN) {
    fraction = lua_toboolean(L, -2) ? 1.0 : 0.0;
    return "";
  }
  if (lua_type(L, -2) == LUA_TNUMBER) {
    fraction = lua_tonumber(L, -2);
    if (fraction >= 0 && fraction <= 1) return "";
    const std::string problem = "the check returned " + formatNumber(fraction) + ", expected true/false or a number in [0, 1]";
    fraction = 0;
    return problem;
  }
  return std::string("the check returned ") + luaL_typename(L, -2) + ", expected true/false or a number in [0, 1]";
}

// The output of a judged check: the detail of a pass; "Partial credit (P%)" or "Test Failed"
// with the message, the detail and what the solution printed otherwise.
std::string judgedOutput(const Check& c, const RunRecord& student, double fraction, const std::string& detail,
                         const std::string& failHead) {
  if (fraction >= 1.0) return detail;
  if (fraction > 0) {
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.0f%%", fraction * 100);
    return withPrinted(student, "Partial credit (" + std::string(pct) + ")" + (c.message.empty() ? "" : ": " + c.message) +
                                    (detail.empty() ? "" : "\n" + detail));
  }
  return withPrinted(student, failHead + (detail.empty() ? "" : "\n" + detail));
}

}  // namespace

CheckVerdict judge(const Lab& lab, int checkIndex, const RunRecord& student, const RunRecord* reference) {
  const Check& c = lab.checks[static_cast<std::size_t>(checkIndex)];
  CheckVerdict v;
  v.index = checkIndex;
  v.maxScore = c.points;
  // The check's name is shown beside its verdict already: without a message, not again here.
  const std::string failHead = c.message.empty() ? "Test Failed" : "Test Failed: " + c.message;
  if (student.graderFault())
    return notGraded(v, "experiment '" + c.experiment + "' failed in the lab's or the grader's code: " + student.error);
  if (student.interrupted()) return notGraded(v, student.error);
  if (!student.ok) {
    v.output = withPrinted(student, failHead + "\n" + student.error);
    return v;
  }
  if (c.usesReference && (!reference || !reference->ok))
    return notGraded(v, "the reference solution's run of experiment '" + c.experiment + "' failed: " +
                            (reference ? reference->error : std::string("it was not run")));
  lua_State* L = lab.L();
  std::string error;
  if (!callCheck(L, c, student, reference, error)) {
    lua_settop(L, 0);
    return notGraded(v, "check '" + c.name + "' raised an error: " + firstPart(error, nullptr));
  }
  double fraction = 0;
  const std::string problem = verdictFraction(L, fraction);
  std::string detail;
  if (lua_type(L, -1) == LUA_TSTRING || lua_type(L, -1) == LUA_TNUMBER) detail = lua_tostring(L, -1);
  lua_settop(L, 0);
  if (!problem.empty()) return notGraded(v, "check '" + c.name + "': " + problem);
  v.score = c.points * fraction;
  v.passed = fraction >= 1.0;
  v.output = judgedOutput(c, student, fraction, detail, failHead);
  return v;
}

std::string formatNumber(double x) {
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[32];
  if (x != 0 && (std::abs(x) < 1e-2 || std::abs(x) >= 1e5))
    std::snprintf(buf, sizeof buf, "%.2e", x);
  else
    std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

}  // namespace osclab::grader
