# Benchmarks (issue 7): `cmake --build <build> --target osclab_bench && <build>/bench/osclab_bench`.
add_executable(osclab_bench bench_engine.cpp)
target_link_libraries(osclab_bench PRIVATE osclab_engine osclab_warnings)
# The Lua controller against the built-in one: `<build>/bench/osclab_bench_lua`.
add_executable(osclab_bench_lua bench_lua.cpp)
target_link_libraries(osclab_bench_lua PRIVATE osclab_lua osclab_warnings)
