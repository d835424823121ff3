# Benchmarks (issue 7, docs/performance.md). All of them, with one command:
#   cmake --build <build> --target bench        (about 10 minutes on 2 cores)
# or one at a time: <build>/bench/osclab_bench [--quick], <build>/bench/osclab_bench_lua [--quick],
# bench/bench_commands.sh <build>.
add_executable(osclab_bench bench_engine.cpp)          # the simulation loop: integrators, cost, accuracy
target_link_libraries(osclab_bench PRIVATE osclab_engine osclab_warnings)
add_executable(osclab_bench_lua bench_lua.cpp)         # a Lua controller against the built-in one
target_link_libraries(osclab_bench_lua PRIVATE osclab_lua osclab_warnings)

add_custom_target(bench
  COMMAND osclab_bench
  COMMAND osclab_bench_lua
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/bench_commands.sh" "${CMAKE_BINARY_DIR}"
  DEPENDS osclab_bench osclab_bench_lua osclab
  WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "osclab benchmarks: the loop, the Lua controller, grading and start-up (docs/performance.md)")
