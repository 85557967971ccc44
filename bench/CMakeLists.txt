# Every bench/<name>.cpp is one Google Benchmark executable, bench_<name>.
# Run them all with scripts/bench.sh; bench/README.md keeps the figures.
file(GLOB VAGUS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# bench/ is read last, so every library exists here: the benchmarks link what they measure
# themselves, and no library knows about its benchmark.
set(VAGUS_BENCH_LINKS_avatar vagus_avatar_fixture)  # tests/support/avatar_fixture.h
set(VAGUS_BENCH_LINKS_broker vagus_stomp)
set(VAGUS_BENCH_LINKS_http vagus_http)
set(VAGUS_BENCH_LINKS_media vagus_media vagus_server_render)
set(VAGUS_BENCH_LINKS_outputs vagus_outputs)
set(VAGUS_BENCH_LINKS_server vagus_server_render)
set(VAGUS_BENCH_LINKS_stimuli vagus_grid)
set(VAGUS_BENCH_LINKS_stream vagus_http nlohmann_json::nlohmann_json)
foreach(src ${VAGUS_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE vagus_realizer vagus_renderer benchmark::benchmark
                        Threads::Threads)
  if(TARGET vagus_server)
    target_link_libraries(bench_${name} PRIVATE vagus_server)
  endif()
  # What this benchmark measures beyond those (VAGUS_BENCH_LINKS_<name>, below).
  if(DEFINED VAGUS_BENCH_LINKS_${name})
    target_link_libraries(bench_${name} PRIVATE ${VAGUS_BENCH_LINKS_${name}})
  endif()
  vagus_target_defaults(bench_${name})
endforeach()

# bench/load.cpp runs the real vagusd (bench/vagusd_process.h).
if(TARGET bench_load AND TARGET vagusd)
  add_dependencies(bench_load vagusd)
endif()

# bench/server.cpp also measures feedback latency with the live renderer on.
if(TARGET bench_server)
  target_compile_definitions(bench_server PRIVATE VAGUS_BENCH_RENDER=1)
endif()
# bench/stream.cpp runs the real vagusd with rendering and HTTP.
if(TARGET bench_stream AND TARGET vagusd)
  add_dependencies(bench_stream vagusd)
endif()
