add_executable(bench_sim bench_plant.cpp)
target_link_libraries(bench_sim PRIVATE cocarry_sim benchmark::benchmark cocarry_warnings)
