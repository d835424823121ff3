# Catch2 2.13 (Debian's catch2 package) as a single header; one main shared by all test executables.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(osclab_test_main STATIC test_main.cpp)
target_link_libraries(osclab_test_main PUBLIC Catch2::Catch2 Eigen3::Eigen)
target_include_directories(osclab_test_main PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")

# tests/ mirrors the source tree: each folder adds its own test executables.
file(GLOB test_dirs LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir ${test_dirs})
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory("${dir}")
  endif()
endforeach()
