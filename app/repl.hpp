// `osclab repl`: an interactive Lua prompt with the whole lab API loaded, as a scratch script
// has it (osclab.*, vec, mat, osclab.labkit, osclab.expect), for exploring before writing a
// solution.
#pragma once

#include <cstdio>
#include <iosfwd>
#include <string>

namespace osclab::app {

struct ReplOptions {
  std::string outputDirectory = "out/repl";  // where plots and CSVs written from the prompt go
  bool interactive = false;  // a terminal: banner, prompts, and line editing with history (readline)
};

/// Reads chunks from `in` until end of input or a line `exit` (or `quit`), and runs each in one
/// Lua state, as lua.c does: a line that is an expression (or `= expr`) prints its values; a
/// line that does not yet make a whole chunk (Lua's "<eof>" syntax error) continues on the next
/// line; an error is printed to `err` and the prompt goes on. Values and print() go to stdout.
/// Returns the exit code: 0.
int runRepl(const ReplOptions& options, std::FILE* in, std::ostream& err);

/// Whether this build edits lines with GNU readline (osclab built with libreadline-dev).
bool replHasReadline();

}  // namespace osclab::app
