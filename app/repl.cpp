// `osclab repl`: lua.c's read-eval-print loop over a lab script's Lua state.
#include "app/repl.hpp"

#include <unistd.h>

#include <cstring>
#include <iostream>
#include <memory>
#include <optional>

#include "grader/lab/lab.hpp"
#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lauxlib.h>
#include <lualib.h>
}

#ifdef OSCLAB_HAVE_READLINE
#include <readline/history.h>
#include <readline/readline.h>
#endif

namespace osclab::app {

namespace {

/// One line of input without its newline; nullopt at the end of the input.
std::optional<std::string> readLine(std::FILE* in, bool interactive, const char* prompt) {
#ifdef OSCLAB_HAVE_READLINE
  if (interactive && in == stdin) {
    char* line = ::readline(prompt);
    if (!line) return std::nullopt;
    std::string s(line);
    std::free(line);
    return s;
  }
#endif
  if (interactive) {
    std::fputs(prompt, stdout);
    std::fflush(stdout);
  }
  std::string s;
  int c;
  while ((c = std::fgetc(in)) != EOF && c != '\n') s += static_cast<char>(c);
  if (c == EOF && s.empty()) return std::nullopt;
  return s;
}

void remember(const std::string& chunk, bool interactive) {
#ifdef OSCLAB_HAVE_READLINE
  if (interactive && !chunk.empty()) ::add_history(chunk.c_str());
#else
  (void)chunk, (void)interactive;
#endif
}

/// A syntax error at the end of the text: the chunk is incomplete, as lua.c tells.
bool incomplete(lua_State* L, int status) {
  if (status != LUA_ERRSYNTAX) return false;
  std::size_t n = 0;
  const char* msg = lua_tolstring(L, -1, &n);
  const std::size_t mark = std::strlen("<eof>");
  return n >= mark && std::strcmp(msg + n - mark, "<eof>") == 0;
}

/// The error's message (a non-string error object through tostring), as the message handler.
int message(lua_State* L) {
  if (lua_type(L, 1) != LUA_TSTRING) luaL_tolstring(L, 1, nullptr);
  return 1;
}

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

/// The state a scratch script runs in: the whole API, osclab.args empty, outputs into `out`.
lua_State* newState(const std::string& out) {
  lua_State* L = luaL_newstate();
  if (!L) throw std::runtime_error("cannot create a Lua state (out of memory)");
  luaL_openlibs(L);
  lua::openOsclab(L);
  lua_pop(L, 1);
  grader::openLabHelpers(L);
  lua_getglobal(L, "osclab");
  lua_newtable(L);
  lua_setfield(L, -2, "args");
  lua_pop(L, 1);
  lua::setOutputDirectory(L, out);
  return L;
}

/// Loads the next chunk: a line as an expression (`return line`; `= expr` too), else lines
/// until they make a whole chunk. Leaves the function (or the syntax error) on the stack;
/// nullopt at the end of the input or at `exit`.
std::optional<int> loadChunk(lua_State* L, std::FILE* in, bool interactive) {
  std::optional<std::string> line = readLine(in, interactive, "> ");
  if (!line) return std::nullopt;
  const std::string t = trimmed(*line);
  if (t == "exit" || t == "quit" || t == "exit()" || t == "os.exit()") return std::nullopt;
  std::string text = t.rfind('=', 0) == 0 && t.rfind("==", 0) != 0 ? t.substr(1) : *line;
  const std::string asExpression = "return " + text;
  if (luaL_loadbuffer(L, asExpression.data(), asExpression.size(), "=stdin") == LUA_OK) {
    remember(*line, interactive);
    return LUA_OK;
  }
  lua_pop(L, 1);
  std::string chunk = *line;
  for (;;) {
    const int status = luaL_loadbuffer(L, chunk.data(), chunk.size(), "=stdin");
    if (!incomplete(L, status)) {
      remember(chunk, interactive);
      return status;
    }
    std::optional<std::string> more = readLine(in, interactive, ">> ");
    if (!more) {  // the input ended inside a chunk: say what Lua says of it
      remember(chunk, interactive);
      return status;
    }
    lua_pop(L, 1);
    chunk += "\n" + *more;
  }
}

/// Prints the values on the stack above `base` with the state's print (tostring of each).
void printValues(lua_State* L, int base, std::ostream& err) {
  const int n = lua_gettop(L) - base;
  if (n == 0) return;
  lua_getglobal(L, "print");
  lua_insert(L, base + 1);
  if (lua_pcall(L, n, 0, 0) != LUA_OK) {
    err << "error calling print: " << lua_tostring(L, -1) << "\n";
    lua_pop(L, 1);
  }
}

}  // namespace

bool replHasReadline() {
#ifdef OSCLAB_HAVE_READLINE
  return true;
#else
  return false;
#endif
}

int runRepl(const ReplOptions& options, std::FILE* in, std::ostream& err) {
  std::unique_ptr<lua_State, void (*)(lua_State*)> state(newState(options.outputDirectory), lua_close);
  lua_State* L = state.get();
  if (options.interactive)
    std::printf("osclab's Lua prompt (%s) with the whole API (osclab.*, vec, mat). An expression prints its value; exit or "
                "Ctrl-D leaves.\nPlots and CSVs go to %s/. The API: docs/lua_api.md.\n",
                LUA_RELEASE, options.outputDirectory.c_str());
  for (;;) {
    lua_settop(L, 0);
    const std::optional<int> status = loadChunk(L, in, options.interactive);
    if (!status) break;
    if (*status != LUA_OK) {
      std::fflush(stdout);
      err << lua_tostring(L, -1) << std::endl;
      continue;
    }
    lua_pushcfunction(L, message);
    lua_insert(L, 1);
    if (lua_pcall(L, 0, LUA_MULTRET, 1) != LUA_OK) {
      std::fflush(stdout);
      err << lua_tostring(L, -1) << std::endl;
      continue;
    }
    printValues(L, 1, err);
    std::fflush(stdout);
  }
  if (options.interactive) std::printf("\n");
  std::fflush(stdout);
  return 0;
}

}  // namespace osclab::app
