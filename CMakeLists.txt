cmake_minimum_required(VERSION 3.18)
project(osclab VERSION 0.1.0 LANGUAGES CXX)

# Simbody 3.7's headers do not compile as C++20 (see docs/architecture.md).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# 3.6 (3.6.1) is Ubuntu 22.04's, Gradescope's default image; Debian 12 and Ubuntu 24.04 have 3.7.
# osclab needs nothing version-specific (tools/check-simbody-3.6.sh runs the suite against 3.6.1);
# should it ever, give engine/ Simbody_VERSION as one compile definition and keep the difference there.
find_package(Simbody 3.6 REQUIRED CONFIG)
message(STATUS "osclab: Simbody ${Simbody_VERSION} from ${Simbody_DIR}")
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED CONFIG)  # liburdfdom-dev: URDF in (engine/urdf.cpp)
# TinyXML 1 (libtinyxml-dev), for the line of an XML error in a URDF (engine/urdf.cpp). urdfdom 3
# (Debian 12, Ubuntu 22.04) parses with it and pulls it in; urdfdom 4 (Ubuntu 24.04) parses with
# TinyXML2 instead, so it is found and linked here by name.
find_path(TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(TINYXML_LIBRARY tinyxml REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LUA REQUIRED IMPORTED_TARGET lua5.4)

# Memory errors: -DOSCLAB_SANITIZE=ON builds everything with AddressSanitizer and UBSan, and any
# undefined behaviour stops the program (a failing test), not just a message. .ci/run builds the
# sandbox, grader and binding tests that way in a second build folder (docs/sandbox.md).
option(OSCLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# The labs' mutation-score tests (tests/labs, label "mutation"): minutes per lab, so off unless
# asked for; .ci/run turns them on.
option(OSCLAB_MUTATION_TESTS "Register the labs' mutation-score tests (osclab mutants, label mutation)" OFF)
if(OSCLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only (Simbody's headers are system headers).
add_library(osclab_warnings INTERFACE)
target_compile_options(osclab_warnings INTERFACE -Wall -Wextra)

# Where installed labs, solutions and docs live; the executable finds them there or in the source tree.
include(GNUInstallDirs)
set(OSCLAB_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/osclab")

add_subdirectory(engine)
foreach(dir sandbox plot report lua_bindings grader app bench)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

install(DIRECTORY labs solutions starters docs DESTINATION "${OSCLAB_DATA_DIR}" OPTIONAL)
