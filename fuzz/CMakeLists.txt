# fuzz/: libFuzzer targets (parser, bus, front ends, RFC 2217's Telnet session). With LSS_FUZZ (clang,
# scripts/fuzz.sh) they link libFuzzer under ASan+UBSan; otherwise each links
# replay_main.cpp and a test replays the seed corpus built from the transcripts
# and the docs' TOML examples (fuzz/make_seeds.py), so the targets never rot.
set(LSS_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
file(GLOB LSS_FUZZ_SEED_SOURCES CONFIGURE_DEPENDS ${LSS_INCLUDE_ROOT}/tests/transcripts/*.lss
     ${LSS_INCLUDE_ROOT}/docs/*.md)
add_custom_command(OUTPUT ${LSS_FUZZ_SEEDS}/stamp
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${LSS_FUZZ_SEEDS}
  COMMAND ${CMAKE_COMMAND} -E touch ${LSS_FUZZ_SEEDS}/stamp
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py ${LSS_FUZZ_SEED_SOURCES} ${LSS_INCLUDE_ROOT}/README.md
  COMMENT "fuzz: seed corpus from the transcripts and the docs")
add_custom_target(fuzz_seeds ALL DEPENDS ${LSS_FUZZ_SEEDS}/stamp)

set(LSS_FUZZ_TARGETS parser bus front_ends rfc2217)
set(LSS_FUZZ_LIBS_parser lss_protocol)
set(LSS_FUZZ_LIBS_bus lss_bus)
set(LSS_FUZZ_LIBS_front_ends lss_control lss_options lss_bus)
set(LSS_FUZZ_LIBS_rfc2217 lss_io)
# Inputs that once broke an invariant are replayed with the seeds: fuzz/regressions/<target>/.

foreach(t ${LSS_FUZZ_TARGETS})
  if(LSS_FUZZ)
    add_executable(fuzz_${t} ${t}_fuzz.cpp)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${t} ${t}_fuzz.cpp replay_main.cpp)
    add_test(NAME fuzz_seeds_${t} COMMAND fuzz_${t} ${LSS_FUZZ_SEEDS}/${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(fuzz_seeds_${t} PROPERTIES TIMEOUT 120)
  endif()
  target_include_directories(fuzz_${t} PRIVATE ${LSS_INCLUDE_ROOT})
  target_link_libraries(fuzz_${t} PRIVATE ${LSS_FUZZ_LIBS_${t}})
  add_dependencies(fuzz_${t} fuzz_seeds)
endforeach()
