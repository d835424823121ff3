// The new-lab skeleton's files (app/templates/), embedded at build time. @ID@ and @TITLE@ are
// replaced by the lab's id and title.
#pragma once

namespace osclab::app {
extern const char* const kTemplate_lab;
extern const char* const kTemplate_starter;
extern const char* const kTemplate_solution;
extern const char* const kTemplate_handout;
}  // namespace osclab::app
