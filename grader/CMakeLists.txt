# The grader in rooms (grader/README.md): one static library per folder, each linking only the
# rooms below it. The direction is enforced at compile time: a room's sources see, ahead of the
# source tree, a "fence" folder holding for every header of a room it may not use a stand-in of
# the same path that stops the build with #error, so `#include "grader/lab/lab.hpp"` in
# grader/sandbox/ fails to compile, naming the file and the rule.
find_package(nlohmann_json 3 REQUIRED)

# Bottom to top. A room may use the rooms it names (and, through them, theirs); never one above.
set(osclab_grader_rooms sandbox mutator lab grading practice mutation)

# osclab_grader_room(<room> [USES <rooms below>...] [LINKS <other targets>...]): the target
# osclab_grader_<room> from grader/<room>/*.cpp, and its fence.
function(osclab_grader_room room)
  cmake_parse_arguments(arg "" "" "USES;LINKS" ${ARGN})
  set(target osclab_grader_${room})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp")
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} PUBLIC "${PROJECT_SOURCE_DIR}")
  set(allowed ${room})
  foreach(used ${arg_USES})
    target_link_libraries(${target} PUBLIC osclab_grader_${used})
    list(APPEND allowed ${used} ${osclab_grader_${used}_reach})
  endforeach()
  list(REMOVE_DUPLICATES allowed)
  set(osclab_grader_${room}_reach ${allowed} PARENT_SCOPE)
  target_link_libraries(${target} PUBLIC ${arg_LINKS} PRIVATE osclab_warnings)

  # The fence: the rooms it may not reach, and app/ (nothing in the grader calls the command).
  set(fence "${CMAKE_CURRENT_BINARY_DIR}/fence/${room}")
  file(REMOVE_RECURSE "${fence}")
  set(forbidden app)
  foreach(other ${osclab_grader_rooms})
    if(NOT other IN_LIST allowed)
      list(APPEND forbidden grader/${other})
    endif()
  endforeach()
  foreach(dir ${forbidden})
    file(GLOB headers RELATIVE "${PROJECT_SOURCE_DIR}" CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/${dir}/*.hpp")
    foreach(header ${headers})
      file(WRITE "${fence}/${header}"
           "#error \"grader/${room} may not include ${header}: ${dir} is not below it (grader/README.md)\"\n")
    endforeach()
  endforeach()
  target_include_directories(${target} BEFORE PRIVATE "${fence}")
endfunction()

# The student's code: its lua_State, the forked worker, limits, signals, untrusted files.
osclab_grader_room(sandbox LINKS osclab_lua PkgConfig::LUA)
# The source mutator (Lua tokens and the mutation rules): a leaf, so the lab can name its rules.
osclab_grader_room(mutator LINKS PkgConfig::LUA)
# Loading a lab, running its experiments in workers, judging checks.
osclab_grader_room(lab USES sandbox mutator LINKS osclab_lua osclab_report nlohmann_json::nlohmann_json)
# Grading a submission or a class, and its outputs (text, results.json, JUnit, gradebook, Gradescope).
osclab_grader_room(grading USES lab sandbox LINKS osclab_report nlohmann_json::nlohmann_json)
# The practice run (`osclab run`): the visible checks, the report page, the viewer.
osclab_grader_room(practice USES lab sandbox LINKS osclab_report)
# Grading a solution's mutants as a class (`osclab mutants`).
osclab_grader_room(mutation USES grading lab mutator)

# Everything, for the command and the grader's tests.
add_library(osclab_grader INTERFACE)
foreach(room ${osclab_grader_rooms})
  target_link_libraries(osclab_grader INTERFACE osclab_grader_${room})
endforeach()
