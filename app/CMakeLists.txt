# The `osclab` command, two programs (docs/architecture.md):
#   osclab       the front end users run: parses the command line and answers --help, --version
#                and usage errors itself, linking none of the engine (fast start-up); for the
#                rest it executes the core, found next to it or in libexec/osclab/;
#   osclab-core  the full program over the grader (practice runs, grading, Gradescope, new-lab
#                skeletons), parsing the same command line with the same code (command_line.cpp).
# Building the target `osclab` builds both. The new-lab templates in templates/ are embedded
# into the core.
find_package(CLI11 CONFIG REQUIRED)

set(template_names lab starter solution handout)
set(template_cpp "${CMAKE_CURRENT_BINARY_DIR}/templates.cpp")
set(template_text "// Generated from app/templates/ by app/CMakeLists.txt: do not edit.\n#include \"app/templates.hpp\"\nnamespace osclab::app {\n")
foreach(name ${template_names})
  file(GLOB template_file "${CMAKE_CURRENT_SOURCE_DIR}/templates/${name}.*")
  file(READ "${template_file}" content)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${template_file}")
  string(APPEND template_text "const char* const kTemplate_${name} = R\"osclab_template(${content})osclab_template\";\n")
endforeach()
string(APPEND template_text "}  // namespace osclab::app\n")
# Written through a copy so the .cpp changes (and rebuilds) only when a template does.
file(WRITE "${template_cpp}.tmp" "${template_text}")
configure_file("${template_cpp}.tmp" "${template_cpp}" COPYONLY)

# The command line, help text and version: the one copy both programs link.
add_library(osclab_command_line STATIC command_line.cpp)
target_include_directories(osclab_command_line PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_command_line PRIVATE CLI11::CLI11 osclab_warnings)
target_compile_definitions(osclab_command_line PRIVATE OSCLAB_VERSION="${PROJECT_VERSION}")

add_executable(osclab_core main.cpp new_lab.cpp repl.cpp "${template_cpp}")
set_target_properties(osclab_core PROPERTIES OUTPUT_NAME osclab-core)
target_include_directories(osclab_core PRIVATE "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_core PRIVATE osclab_command_line osclab_grader_grading osclab_grader_practice
                      osclab_grader_mutation osclab_warnings)
# `osclab repl` edits lines with GNU readline when it is there (libreadline-dev), with history;
# without it, plain lines (no editing).
find_path(READLINE_INCLUDE_DIR readline/readline.h)
find_library(READLINE_LIBRARY readline)
option(OSCLAB_READLINE "Line editing and history in osclab repl with GNU readline" ON)
if(OSCLAB_READLINE AND READLINE_INCLUDE_DIR AND READLINE_LIBRARY)
  target_include_directories(osclab_core PRIVATE "${READLINE_INCLUDE_DIR}")
  target_link_libraries(osclab_core PRIVATE "${READLINE_LIBRARY}")
  target_compile_definitions(osclab_core PRIVATE OSCLAB_HAVE_READLINE)
  message(STATUS "osclab: osclab repl with GNU readline (${READLINE_LIBRARY})")
else()
  message(STATUS "osclab: osclab repl without line editing (no libreadline-dev, or OSCLAB_READLINE=OFF)")
endif()
target_compile_definitions(osclab_core PRIVATE
  OSCLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OSCLAB_INSTALLED_SOURCE_DIR="${OSCLAB_DATA_DIR}/src")

# The installed core's folder relative to the installed front end's (../libexec/osclab by default).
set(OSCLAB_CORE_INSTALL_DIR "${CMAKE_INSTALL_LIBEXECDIR}/osclab")
file(RELATIVE_PATH core_from_bindir "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBEXECDIR}/osclab")
add_executable(osclab front_end.cpp)
target_link_libraries(osclab PRIVATE osclab_command_line osclab_warnings)
# Linked statically: no dynamic loader, no libstdc++ to load and relocate, about half the
# start-up CPU time of a dynamically linked C++ program (docs/performance.md). It only parses
# its arguments and calls execv: nothing in it needs what static glibc lacks (NSS, dlopen).
target_link_options(osclab PRIVATE -static)
target_compile_definitions(osclab PRIVATE OSCLAB_CORE_FROM_BINDIR="${core_from_bindir}")
# For tests/app, which checks the installed layout.
set_target_properties(osclab PROPERTIES OSCLAB_CORE_FROM_BINDIR "${core_from_bindir}")
# Whoever builds (or runs) `osclab` needs the core next to it.
add_dependencies(osclab osclab_core)

install(TARGETS osclab RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
install(TARGETS osclab_core RUNTIME DESTINATION "${OSCLAB_CORE_INSTALL_DIR}")
# The sources `osclab gradescope` bundles, for an installed osclab without its source tree.
foreach(dir cmake engine plot report lua_bindings grader app sandbox)
  if(EXISTS "${PROJECT_SOURCE_DIR}/${dir}")
    install(DIRECTORY "${PROJECT_SOURCE_DIR}/${dir}" DESTINATION "${OSCLAB_DATA_DIR}/src")
  endif()
endforeach()
install(FILES "${PROJECT_SOURCE_DIR}/CMakeLists.txt" DESTINATION "${OSCLAB_DATA_DIR}/src")
install(PROGRAMS "${PROJECT_SOURCE_DIR}/setup.sh" DESTINATION "${OSCLAB_DATA_DIR}/src")
