# The `osclab` executable: the command line over the grader (practice runs, grading, Gradescope,
# new-lab skeletons). The new-lab templates in templates/ are embedded into the binary.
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

add_executable(osclab main.cpp new_lab.cpp "${template_cpp}")
target_include_directories(osclab PRIVATE "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab PRIVATE osclab_grader CLI11::CLI11 osclab_warnings)
target_compile_definitions(osclab PRIVATE
  OSCLAB_VERSION="${PROJECT_VERSION}"
  OSCLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OSCLAB_INSTALLED_SOURCE_DIR="${OSCLAB_DATA_DIR}/src")

install(TARGETS osclab RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
# The sources `osclab gradescope` bundles, for an installed osclab without its source tree.
foreach(dir cmake engine plot lua_bindings grader app sandbox)
  if(EXISTS "${PROJECT_SOURCE_DIR}/${dir}")
    install(DIRECTORY "${PROJECT_SOURCE_DIR}/${dir}" DESTINATION "${OSCLAB_DATA_DIR}/src")
  endif()
endforeach()
install(FILES "${PROJECT_SOURCE_DIR}/CMakeLists.txt" DESTINATION "${OSCLAB_DATA_DIR}/src")
install(PROGRAMS "${PROJECT_SOURCE_DIR}/setup.sh" DESTINATION "${OSCLAB_DATA_DIR}/src")
