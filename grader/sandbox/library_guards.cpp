// The sandbox's guarded library functions (see sandbox_core.hpp, docs/sandbox.md): a host message
// handler that never calls __tostring, aborts no pcall can catch, setmetatable without finalizers,
// __index chains walked with every step charged, print, load, patterns and the table library bounded.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

// ---- Host message handler: never calls __tostring or __name -----------------------------------
int hostMessageHandler(lua_State* L) {
  Impl* I = implOf(L);
  if (I->abort != Abort::None) {
    lua_pushstring(L, I->abortText.c_str());
    return 1;
  }
  switch (lua_type(L, 1)) {
    case LUA_TSTRING: lua_settop(L, 1); return 1;
    case LUA_TNUMBER: lua_pushstring(L, lua_tostring(L, 1)); return 1;
    default:
      lua_pushfstring(L, "(error object is a %s value)", lua_typename(L, lua_type(L, 1)));
      return 1;
  }
}

// ---- Wrappers that keep aborts uncatchable ----------------------------------------------------
int resultsFromBase(lua_State* L, int /*status*/, lua_KContext base) {
  rethrowIfStopped(L);
  return lua_gettop(L) - static_cast<int>(base);
}

// pcall, coroutine.resume, coroutine.close: call the original (upvalue 1) with all arguments,
// yieldable, then rethrow an abort it may have caught.
int callOriginalThenRethrow(lua_State* L) {
  const int n = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_callk(L, n, LUA_MULTRET, 0, resultsFromBase);
  return resultsFromBase(L, LUA_OK, 0);
}

// The student's xpcall handler runs through this guard: after an abort it is not called at all
// (hooks are off while an error raised by the hook is being handled, so a looping handler would
// otherwise never be stopped).
int guardedMessageHandler(lua_State* L) {
  Impl* I = implOf(L);
  if (I->abort != Abort::None) {
    lua_pushstring(L, I->abortText.c_str());
    return 1;
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, lua_gettop(L) - 1, 1);
  return 1;
}

int sandboxXpcall(lua_State* L) {
  luaL_checktype(L, 2, LUA_TFUNCTION);  // as Lua's own xpcall
  lua_pushvalue(L, 2);
  lua_pushcclosure(L, guardedMessageHandler, 1);
  lua_replace(L, 2);
  return callOriginalThenRethrow(L);
}

// ---- setmetatable: no finalizers, no to-be-closed values, no weak tables ----------------------
// Lua reads a metatable's fields when it needs them: __close when a to-be-closed variable is
// closed, __mode at every collection, __gc's presence once at setmetatable. So refusing them at
// setmetatable time is not enough: a student could add them to the metatable afterwards. The
// sandbox's setmetatable therefore installs, as the real metatable, a SANITISED COPY of the
// student's: the events Lua reads (kCopiedEvents) without __gc, __close and __mode, and
// __metatable = the student's table, so getmetatable(t) still returns what the student passed
// and later edits to it are harmless. Student code never sees a copy (getmetatable returns its
// __metatable; metamethods receive the objects, not metatables).
// Each student metatable has one copy (a weak-keyed table in the registry maps it to its copy),
// refreshed from it at every setmetatable with it; so metamethods added to a class after some of
// its objects were made take effect at the next setmetatable with that class. Methods looked up
// through `__index = Class` are always current: __index is the class table itself.
constexpr const char* kCopiedEvents[] = {
    "__index", "__newindex", "__call", "__len", "__eq", "__lt", "__le", "__unm", "__add", "__sub",
    "__mul", "__div", "__mod", "__pow", "__idiv", "__band", "__bor", "__bxor", "__shl", "__shr",
    "__bnot", "__concat", "__tostring", "__name", "__pairs"};
const char kOriginalKey = 0;  // copy[&kOriginalKey]: the student metatable it mirrors

// The metatable at idx (a student's table) is refused if it has __gc, __close or __mode, or a
// __call that is not a function: Lua follows a __call that is a callable table inside the
// interpreter, re-inserting the callee every time, so `setmetatable(t, { __call = t })` makes
// `t()` loop for minutes in C with no hook to stop it. Raw reads, like the collector's own.
void refuseFinalizers(lua_State* L, int idx) {
  for (const char* field : {"__gc", "__close", "__mode"}) {
    lua_pushstring(L, field);
    const bool present = lua_rawget(L, idx) != LUA_TNIL;
    lua_pop(L, 1);
    if (present) {
      markStop(L, Abort::Forbidden,
               std::string("forbidden: setmetatable with a '") + field +
                   "' field is refused in the sandbox (finalizers, to-be-closed values and weak "
                   "tables are not allowed)");
      raiseAbort(L, implOf(L));
    }
  }
  lua_pushliteral(L, "__call");
  const int call = lua_rawget(L, idx);
  lua_pop(L, 1);
  if (call != LUA_TNIL && call != LUA_TFUNCTION) {
    markStop(L, Abort::Forbidden,
             "forbidden: setmetatable with a '__call' that is not a function is refused in the "
             "sandbox (a chain of callable tables loops inside the interpreter)");
    raiseAbort(L, implOf(L));
  }
}

// ---- __index and __newindex chains, walked with every step charged ---------------------------
// Lua follows an __index (or __newindex) that is a table inside the interpreter, up to 2000
// tables per access, with no hook in between: one instruction, or one lookup by a C function
// (gsub's replacement table, table.concat), could walk 2000 tables, uncounted. So a sanitised
// copy's __index/__newindex is never the student's table itself but a C closure over it that
// walks the chain as Lua would (raw lookups, the next table's __index), charging
// kUnitsPerChainStep per table visited. Methods of a class (`Class.__index = Class`) are found in one step.
constexpr int kMaxTagLoop = 2000;  // Lua's own limit (MAXTAGLOOP) on a chain's length

int indexThrough(lua_State* L);
int newindexThrough(lua_State* L);

// If the value on top of the stack is one of the walkers, replaces it by the table it stands
// for. Returns the type of what is then on top.
int unwrapWalker(lua_State* L, lua_CFunction walker) {
  if (lua_tocfunction(L, -1) == walker && lua_getupvalue(L, -1, 1)) lua_replace(L, -2);
  return lua_type(L, -1);
}

// Pushes cur[key] (cur at stack index -1 is popped) as Lua's own lookup would find it.
void indexCharged(lua_State* L, int key) {
  for (int step = 0; step < kMaxTagLoop; ++step) {
    charge(L, kUnitsPerChainStep);
    if (lua_type(L, -1) != LUA_TTABLE) {  // a string's or userdata's __index: Lua's, bounded
      lua_pushvalue(L, key);
      lua_gettable(L, -2);
      lua_remove(L, -2);
      return;
    }
    lua_pushvalue(L, key);
    if (lua_rawget(L, -2) != LUA_TNIL || !lua_getmetatable(L, -2)) {
      lua_remove(L, -2);
      return;
    }
    lua_pushliteral(L, "__index");
    lua_rawget(L, -2);  // [cur, nil, mt, tm]
    const int tm = unwrapWalker(L, indexThrough);
    lua_replace(L, -3);
    lua_pop(L, 1);  // [cur, tm]
    if (tm == LUA_TNIL) {
      lua_remove(L, -2);
      return;
    }
    if (tm == LUA_TFUNCTION) {
      lua_insert(L, -2);
      lua_pushvalue(L, key);
      lua_call(L, 2, 1);  // the student's function (counted by the hook) or the host's
      return;
    }
    lua_remove(L, -2);  // cur = tm
  }
  luaL_error(L, "'__index' chain too long; possibly a loop");
}

// Stores cur[key] = value (cur at -1 is popped) as Lua's own assignment would.
void newindexCharged(lua_State* L, int key, int value) {
  for (int step = 0; step < kMaxTagLoop; ++step) {
    charge(L, kUnitsPerChainStep);
    if (lua_type(L, -1) != LUA_TTABLE) {
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_settable(L, -3);
      lua_pop(L, 1);
      return;
    }
    lua_pushvalue(L, key);
    const bool present = lua_rawget(L, -2) != LUA_TNIL;
    lua_pop(L, 1);
    int tm = LUA_TNIL;
    if (!present && lua_getmetatable(L, -1)) {
      lua_pushliteral(L, "__newindex");
      lua_rawget(L, -2);
      tm = unwrapWalker(L, newindexThrough);
      lua_remove(L, -2);  // [cur, tm]
      if (tm == LUA_TNIL) lua_pop(L, 1);
    }
    if (tm == LUA_TNIL) {
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_rawset(L, -3);
      lua_pop(L, 1);
      return;
    }
    if (tm == LUA_TFUNCTION) {
      lua_insert(L, -2);
      lua_pushvalue(L, key);
      lua_pushvalue(L, value);
      lua_call(L, 3, 0);
      return;
    }
    lua_remove(L, -2);  // cur = tm
  }
  luaL_error(L, "'__newindex' chain too long; possibly a loop");
}

// The sanitised copy's __index(t, key): the lookup continues in the student's __index table
// (upvalue 1).
int indexThrough(lua_State* L) {
  lua_settop(L, 2);
  lua_pushvalue(L, lua_upvalueindex(1));
  indexCharged(L, 2);
  return 1;
}

// The sanitised copy's __newindex(t, key, value): the assignment goes on into the student's
// __newindex table (upvalue 1).
int newindexThrough(lua_State* L) {
  lua_settop(L, 3);
  lua_pushvalue(L, lua_upvalueindex(1));
  newindexCharged(L, 2, 3);
  return 0;
}

// Pushes the sanitised copy of the student metatable at idx, refreshed from it.
void pushSanitisedCopy(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kCopiesKey);
  const int copies = lua_gettop(L);
  lua_pushvalue(L, idx);
  if (lua_rawget(L, copies) != LUA_TTABLE) {
    lua_pop(L, 1);
    lua_createtable(L, 0, 4);
    lua_pushvalue(L, idx);
    lua_rawsetp(L, -2, &kOriginalKey);
    lua_pushvalue(L, idx);
    lua_pushvalue(L, -2);
    lua_rawset(L, copies);
  }
  const int copy = lua_gettop(L);
  for (const char* event : kCopiedEvents) {
    lua_pushstring(L, event);
    lua_pushvalue(L, -1);
    const int type = lua_rawget(L, idx);
    // A __call changed to a non-function since it was checked is left out (see refuseFinalizers).
    if (type != LUA_TFUNCTION && std::strcmp(event, "__call") == 0) {
      lua_pop(L, 1);
      lua_pushnil(L);
    }
    // A table in __index or __newindex is walked by a charging closure (see indexThrough).
    const bool index = std::strcmp(event, "__index") == 0;
    if (type == LUA_TTABLE && (index || std::strcmp(event, "__newindex") == 0))
      lua_pushcclosure(L, index ? indexThrough : newindexThrough, 1);
    lua_rawset(L, copy);
  }
  lua_pushliteral(L, "__metatable");
  if (lua_rawget(L, idx) == LUA_TNIL) {  // not protected by the student: getmetatable gives mt
    lua_pop(L, 1);
    lua_pushvalue(L, idx);
  }
  lua_setfield(L, copy, "__metatable");
  lua_remove(L, copies);
}

// True if the table at idx has a metatable that Lua's setmetatable would refuse to replace: one
// the student protected with __metatable, or one of the host's (all locked).
bool protectedMetatable(lua_State* L, int idx) {
  if (!lua_getmetatable(L, idx)) return false;
  bool result;
  if (lua_rawgetp(L, -1, &kOriginalKey) != LUA_TNIL) {  // a copy: protected if the student said so
    lua_getfield(L, -2, "__metatable");
    result = !lua_rawequal(L, -1, -2);
    lua_pop(L, 1);
  } else {
    lua_pushliteral(L, "__metatable");
    result = lua_rawget(L, -3) != LUA_TNIL;
    lua_pop(L, 1);
  }
  lua_pop(L, 2);
  return result;
}

int sandboxSetmetatable(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  const int t = lua_type(L, 2);
  luaL_argexpected(L, t == LUA_TNIL || t == LUA_TTABLE, 2, "nil or table");
  if (protectedMetatable(L, 1)) return luaL_error(L, "cannot change a protected metatable");
  lua_settop(L, 2);
  if (t == LUA_TTABLE) {
    refuseFinalizers(L, 2);
    pushSanitisedCopy(L, 2);
    lua_replace(L, 2);
  }
  lua_setmetatable(L, 1);
  return 1;
}

// ---- print: captured, bounded, escaped ---------------------------------------------------------
// (escapeText, the one escaper for student text: grader/sandbox/untrusted.hpp)
// A student's error message as shown: escaped, and at most kMaxMessageBytes.
constexpr std::size_t kMaxMessageBytes = 4000;
std::string studentMessage(const std::string& msg) {
  std::string out = escapeText(std::string_view(msg).substr(0, kMaxMessageBytes));
  if (msg.size() > kMaxMessageBytes) out += "... (message truncated)";
  return out;
}

void appendEscaped(Impl* I, const char* s, std::size_t n) {
  if (I->outputTruncated) return;
  const std::size_t room = I->limits.printBytes - std::min(I->output.size(), I->limits.printBytes);
  const std::string text = escapeText(std::string_view(s, std::min(n, room)));
  I->output.append(text, 0, std::min(text.size(), room));
  if (n > room || text.size() > room) {
    I->output += "\n[output truncated]\n";
    I->outputTruncated = true;
  }
}

// print(...) like Lua's, into the captured output. Vectors and matrices print as tostring shows
// them (vec{ 1, 2 }, bounded by the API's own formatting); other values than strings, numbers,
// booleans and nil print as their type name (no __tostring or __name of the student's is called).
int sandboxPrint(lua_State* L) {
  Impl* I = implOf(L);
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    if (i > 1) appendEscaped(I, "\t", 1);
    std::size_t len = 0;
    const char* s = nullptr;
    switch (lua_type(L, i)) {
      case LUA_TSTRING: s = lua_tolstring(L, i, &len); break;
      case LUA_TNUMBER:
        lua_pushvalue(L, i);
        s = lua_tolstring(L, -1, &len);  // converts the copy, not the argument
        break;
      case LUA_TBOOLEAN: s = lua_toboolean(L, i) ? "true" : "false"; len = std::strlen(s); break;
      case LUA_TUSERDATA:
        if (lua::testVector(L, i) || lua::testMatrix(L, i)) {
          s = luaL_tolstring(L, i, &len);  // the API's __tostring (host metatables are locked)
          break;
        }
        [[fallthrough]];
      default: s = lua_typename(L, lua_type(L, i)); len = std::strlen(s); break;
    }
    appendEscaped(I, s, len);
    lua_settop(L, n);  // the converted copy, if any
  }
  appendEscaped(I, "\n", 1);
  return 0;
}

// ---- load: text only, bounded size ----------------------------------------------------------
int sandboxLoad(lua_State* L) {
  if (lua_type(L, 1) != LUA_TSTRING) {
    markStop(L, Abort::Forbidden,
             "forbidden: load accepts only source text (a string) in the sandbox");
    raiseAbort(L, implOf(L));
  }
  std::size_t len = 0;
  const char* s = lua_tolstring(L, 1, &len);
  if (len > 0 && s[0] == LUA_SIGNATURE[0]) {
    markStop(L, Abort::Forbidden, "forbidden: precompiled (binary) chunks are refused; only "
                                  "source text can be loaded");
    raiseAbort(L, implOf(L));
  }
  if (len > kMaxSourceBytes) {
    markStop(L, Abort::Forbidden, "forbidden: load of a chunk larger than 1 MiB");
    raiseAbort(L, implOf(L));
  }
  const char* chunkname = luaL_optstring(L, 2, "=(load)");
  const bool hasEnv = !lua_isnone(L, 4);
  if (luaL_loadbufferx(L, s, len, chunkname, "t") != LUA_OK) {
    rethrowIfStopped(L);  // e.g. the memory limit reached while parsing
    lua_pushnil(L);
    lua_insert(L, -2);
    return 2;  // nil, message: like load
  }
  if (hasEnv) {
    lua_pushvalue(L, 4);
    if (!lua_setupvalue(L, -2, 1)) lua_pop(L, 1);
  }
  return 1;
}

// ---- Patterns: refuse what can backtrack beyond kMaxPatternSteps ------------------------------
// Lua's matcher backtracks: for each start position (1 if anchored by '^', else n+1), every
// single-character item quantified by '*', '+' or '-' can take n+1 lengths, '?' two, and each
// '%b' or back-reference '%1'..'%9' scans up to n characters; each combination costs at most the
// pattern's length m. So worst-case steps <= starts * (n+1)^(q+r) * 2^o * m. One refinement
// keeps common patterns usable: a quantified item that ends the pattern (only ')' after it)
// never backtracks (once reached, the match succeeds), so it adds at most n+1 steps in all
// instead of a factor. A plain find (or a pattern without specials) is memchr + memcmp:
// (n+1) * m. Calls whose bound exceeds kMaxPatternSteps (5e7, ~0.1 s) are refused. Examples:
// '%s+' or '(%w+)' over any string passes (2(n+1) * m); '(%w+)=(%w+)' passes up to ~2 kB
// (n^2 * 11); '.-.-.-.-b' over 1e6 bytes is refused (1e30).
std::size_t skipSet(const char* p, std::size_t plen, std::size_t i) {
  std::size_t j = i + 1;
  if (j < plen && p[j] == '^') ++j;
  do {  // the first character of a set is literal, even ']'
    if (j >= plen) return plen;
    j += (p[j] == '%') ? 2 : 1;
  } while (j < plen && p[j] != ']');
  return j + 1;
}

double patternWorstCaseSteps(const char* p, std::size_t plen, std::size_t n, bool plain,
                             bool canAnchor) {
  const double N = static_cast<double>(n) + 1;
  const double m = static_cast<double>(std::max<std::size_t>(plen, 1));
  if (plain) return N * m;
  const bool anchored = canAnchor && plen > 0 && p[0] == '^';
  int q = 0, o = 0, r = 0;
  int lastQuantifier = 0;       // 'q' or 'o' if the last item seen was quantified, else 0
  std::size_t lastItemEnd = 0;  // where the last item (with its quantifier) ends
  std::size_t i = anchored ? 1 : 0;
  while (i < plen) {
    const char c = p[i];
    std::size_t end;
    if (c == '(' || c == ')') { ++i; continue; }
    if (c == '%') {
      if (i + 1 >= plen) break;  // malformed: the matcher itself raises
      const char d = p[i + 1];
      if (d == 'b') { ++r; i += 4; lastQuantifier = 0; continue; }
      if (d == 'f') {
        i += 2;
        if (i < plen && p[i] == '[') i = skipSet(p, plen, i);
        lastQuantifier = 0;
        continue;
      }
      if (d >= '0' && d <= '9') { ++r; i += 2; lastQuantifier = 0; continue; }
      end = i + 2;
    } else if (c == '[') {
      end = skipSet(p, plen, i);
    } else {
      end = i + 1;
    }
    lastQuantifier = 0;
    if (end < plen) {
      const char k = p[end];
      if (k == '*' || k == '+' || k == '-') { ++q; ++end; lastQuantifier = 'q'; }
      else if (k == '?') { ++o; ++end; lastQuantifier = 'o'; }
    }
    i = lastItemEnd = end;
  }
  double trailing = 0;
  if (lastQuantifier != 0 &&
      std::all_of(p + std::min(lastItemEnd, plen), p + plen, [](char c) { return c == ')'; })) {
    (lastQuantifier == 'q' ? q : o) -= 1;
    trailing = N;
  }
  return (anchored ? 1.0 : N) * std::pow(N, q + r) * std::pow(2.0, o) * m + trailing;
}

const char* const kPatternFnNames[] = {"string.find", "string.match", "string.gmatch",
                                       "string.gsub"};

void markPatternRefused(lua_State* L, int fn, const char* p, std::size_t plen, std::size_t n,
                        double steps) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.2g steps (limit %.2g)", steps, kMaxPatternSteps);
  const std::string shown = escapeText(std::string_view(p, std::min<std::size_t>(plen, 40)));
  markStop(L, Abort::Forbidden,
           std::string("forbidden: ") + kPatternFnNames[fn] + " with pattern '" + shown +
               (plen > 40 ? "...'" : "'") + " over a " + std::to_string(n) +
               "-byte string could backtrack up to " + buf +
               "; the sandbox refuses patterns that can backtrack without bound");
}

// gsub's replacement table, looked up as a function would be called: the first capture (or the
// whole match) is the key, and the lookup follows __index with every step charged (Lua's own
// table lookup inside gsub would walk a chain of 2000 tables per match, uncounted).
int gsubTableLookup(lua_State* L) {
  lua_settop(L, 1);
  lua_pushvalue(L, lua_upvalueindex(1));
  indexCharged(L, 1);
  return 1;
}

int sandboxPattern(lua_State* L) {
  const int fn = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  std::size_t n = 0, plen = 0;
  luaL_checklstring(L, 1, &n);
  const char* p = luaL_checklstring(L, 2, &plen);
  const bool plain = fn == kFind && lua_toboolean(L, 4);
  const double steps = patternWorstCaseSteps(p, plen, n, plain, fn != kGmatch);
  if (steps > kMaxPatternSteps) {
    markPatternRefused(L, fn, p, plen, n, steps);
    raiseAbort(L, implOf(L));
  }
  charge(L, steps / kPatternStepsPerUnit);  // the bound, not the steps taken: what it may cost
  if (fn == kGsub && lua_type(L, 3) == LUA_TTABLE) {
    lua_pushvalue(L, 3);
    lua_pushcclosure(L, gsubTableLookup, 1);
    lua_replace(L, 3);
  }
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, LUA_MULTRET);  // gsub's replacement function: hooked Lua
  rethrowIfStopped(L);
  return lua_gettop(L);
}

// string.rep: Lua's own loop runs n times even when it copies nothing (rep of "").
int sandboxRep(lua_State* L) {
  std::size_t l = 0, lsep = 0;
  luaL_checklstring(L, 1, &l);
  const lua_Integer n = luaL_checkinteger(L, 2);
  luaL_optlstring(L, 3, "", &lsep);
  if (n <= 0 || l + lsep == 0) {
    lua_pushliteral(L, "");
    return 1;
  }
  const double total = static_cast<double>(l) * static_cast<double>(n) +
                        static_cast<double>(lsep) * static_cast<double>(n - 1);
  Impl* I = implOf(L);
  if (total > static_cast<double>(I->limits.memoryBytes)) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", total);
    markStop(L, Abort::Memory, std::string("memory limit: string.rep would build a string of ") +
                                   buf + " bytes; the limit is " +
                                   std::to_string(I->limits.memoryBytes >> 20) + " MiB");
    raiseAbort(L, I);
  }
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, 1);
  return 1;
}

// ---- table library: no lying lengths, no ranges beyond what memory could hold ------------------
const char* const kTableFnNames[] = {"table.insert", "table.remove", "table.move",
                                     "table.concat", "table.sort",   "table.unpack"};

// These functions loop in C over a length (#t, or a range) and read and write every entry with
// lua_geti/lua_seti, which call __index/__newindex for absent keys. The loop is bounded only if
//  - the length cannot lie: no __len (without it #t is the raw border, at most the table's size,
//    which the memory limit bounds), and
//  - each access is bounded or counted: __index and __newindex are absent, Lua functions (their
//    instructions are counted, the hook runs inside them), or tables that obey the same rule, at
//    most kMaxIndexChain deep. A C function there (e.g. __index = table.unpack) would run a
//    second unbounded C loop per access with no hook in between; a long chain of tables costs up
//    to 2000 lookups per access, again without a hook.
// Objects of a class (`setmetatable(obj, Class)` with Class.__index = Class) pass.
constexpr int kMaxIndexChain = 8;

enum class TableAccess { Bounded, LyingLength, UncountedAccess };

TableAccess tableAccess(lua_State* L, int idx, int depth = 0) {
  if (!lua_getmetatable(L, idx)) return TableAccess::Bounded;
  const int mt = lua_gettop(L);
  TableAccess result = TableAccess::Bounded;
  lua_pushliteral(L, "__len");
  if (depth == 0 && lua_rawget(L, mt) != LUA_TNIL) result = TableAccess::LyingLength;
  lua_settop(L, mt);
  for (const char* field : {"__index", "__newindex"}) {
    if (result != TableAccess::Bounded) break;
    lua_pushstring(L, field);
    lua_rawget(L, mt);
    switch (unwrapWalker(L, field[2] == 'i' ? indexThrough : newindexThrough)) {
      case LUA_TNIL: break;
      case LUA_TFUNCTION:
        if (lua_iscfunction(L, -1)) result = TableAccess::UncountedAccess;
        break;
      case LUA_TTABLE:
        result = depth + 1 >= kMaxIndexChain || !lua_checkstack(L, 4)
                     ? TableAccess::UncountedAccess
                     : tableAccess(L, -1, depth + 1) == TableAccess::Bounded ? TableAccess::Bounded
                                                                             : TableAccess::UncountedAccess;
        break;
      default: result = TableAccess::UncountedAccess;  // a value Lua would call: __call, C code
    }
    lua_settop(L, mt);
  }
  lua_settop(L, mt - 1);
  return result;
}

int sandboxTable(lua_State* L) {
  const int fn = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  Impl* I = implOf(L);
  const double maxRange = static_cast<double>(I->limits.memoryBytes / 16);  // one TValue each
  luaL_checktype(L, 1, LUA_TTABLE);
  TableAccess access = tableAccess(L, 1);
  if (access == TableAccess::Bounded && fn == kMove && lua_type(L, 5) == LUA_TTABLE)
    access = tableAccess(L, 5);
  if (access != TableAccess::Bounded) {
    markStop(L, Abort::Forbidden,
             std::string("forbidden: ") + kTableFnNames[fn] +
                 (access == TableAccess::LyingLength
                      ? " on a table with a __len metamethod (its length could lie and make one "
                        "call run without bound)"
                      : " on a table whose __index or __newindex is a C function or a chain of "
                        "more than 8 tables (each access could run without bound)"));
    raiseAbort(L, I);
  }
  double range = 0;
  if (fn == kMove) {
    const lua_Integer f = luaL_checkinteger(L, 2), e = luaL_checkinteger(L, 3);
    range = static_cast<double>(e) - static_cast<double>(f) + 1;
  } else if (fn == kConcat || fn == kUnpack) {
    const int first = fn == kConcat ? 3 : 2;
    const lua_Integer i = luaL_optinteger(L, first, 1);
    const lua_Integer j = luaL_optinteger(L, first + 1, static_cast<lua_Integer>(lua_rawlen(L, 1)));
    range = static_cast<double>(j) - static_cast<double>(i) + 1;
  }
  if (range > maxRange) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.3g", range);
    markStop(L, Abort::Forbidden, std::string("forbidden: ") + kTableFnNames[fn] + " over " + buf +
                                      " entries, more than the memory limit could hold");
    raiseAbort(L, I);
  }
  // The work: one unit per entry moved, read or written (insert and remove shift up to #t
  // entries, sort compares about n log2 n pairs); lookups through __index tables are charged
  // again by the walkers.
  if (fn == kInsert || fn == kRemove || fn == kSort) {
    const double len = static_cast<double>(lua_rawlen(L, 1));
    range = fn == kSort && len > 1 ? len * std::ceil(std::log2(len)) : len;
  }
  charge(L, range);
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  callOriginalWithPosition(L, nargs, LUA_MULTRET);  // sort's comparator is Lua code: hooked
  rethrowIfStopped(L);
  return lua_gettop(L);
}


}  // namespace osclab::grader::sandbox
