# Every bench/<name>.cpp is one Google Benchmark executable, bench_<name>.
# Run them all with scripts/bench.sh; bench/README.md keeps the figures.
file(GLOB VAGUS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${VAGUS_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE vagus_realizer vagus_renderer benchmark::benchmark
                        Threads::Threads)
  if(TARGET vagus_server)
    target_link_libraries(bench_${name} PRIVATE vagus_server)
  endif()
  vagus_target_defaults(bench_${name})
endforeach()

# bench/load.cpp runs the real vagusd (bench/vagusd_process.h).
if(TARGET bench_load AND TARGET vagusd)
  add_dependencies(bench_load vagusd)
  target_compile_definitions(bench_load PRIVATE VAGUSD_PATH="$<TARGET_FILE:vagusd>")
endif()
