# SPDX-License-Identifier: MIT
# Google Benchmark micro-benchmarks, one executable; files are picked up by folder.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(hapticon_bench ${bench_sources})
target_link_libraries(hapticon_bench PRIVATE hapticon::core hapticon::device benchmark::benchmark
                                             benchmark::benchmark_main)
hapticon_target_defaults(hapticon_bench)
