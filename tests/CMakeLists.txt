pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# strata_test(NAME LIBRARY): CPU tests link strata_core alone (no GL); GL
# tests link the GPU half and the headless contexts.
function(strata_test name lib)
  add_executable(${name} ${name}.c testutil.c)
  target_link_libraries(${name} PRIVATE ${lib} PkgConfig::CMOCKA)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core ${EXR_INCLUDE_DIRS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

strata_test(test_intervals strata_core)
strata_test(test_pyramid strata_core)
strata_test(test_trace strata_core)
strata_test(test_io strata_core)
strata_test(test_import strata_core)
target_include_directories(test_import PRIVATE ${STB_INCLUDE_DIR})
# the real files beside the project, when they are there (the test skips otherwise)
target_compile_definitions(test_import PRIVATE
  STRATA_REAL_DATA="${CMAKE_SOURCE_DIR}/../shared/data/real")
strata_test(test_writers strata_core)
strata_test(test_normals strata_core)
strata_test(test_sculpt strata_core)
strata_test(test_smooth strata_core)
strata_test(test_view strata_core)
# the worked examples beside the project, when they are there (the test skips otherwise)
target_compile_definitions(test_smooth PRIVATE
  STRATA_SMOOTH_EXAMPLES="${CMAKE_SOURCE_DIR}/../shared/data/smooth-examples")
strata_test(test_gpu strata_headless)
strata_test(test_engine strata_headless)
strata_test(test_session strata_session)
target_link_libraries(test_session PRIVATE strata_headless)
if(STRATA_ALLOC_FAIL)
  strata_test(test_alloc_fail strata_headless)
endif()

# Each public header must compile on its own.
file(GLOB STRATA_HEADERS ${CMAKE_SOURCE_DIR}/core/*.h)
set(HEADER_SOURCES "")
foreach(h ${STRATA_HEADERS})
  get_filename_component(base ${h} NAME_WE)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_${base}.c)
  file(WRITE ${src} "#include \"${base}.h\"\n#include \"${base}.h\"\n")
  list(APPEND HEADER_SOURCES ${src})
endforeach()
file(GLOB STRATA_GPU_HEADERS ${CMAKE_SOURCE_DIR}/core/gpu/*.h ${CMAKE_SOURCE_DIR}/glue/*.h)
foreach(h ${STRATA_GPU_HEADERS})
  get_filename_component(base ${h} NAME_WE)
  get_filename_component(dir ${h} DIRECTORY)
  get_filename_component(dir ${dir} NAME)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_${dir}_${base}.c)
  if(dir STREQUAL "gpu")
    file(WRITE ${src} "#include \"gpu/${base}.h\"\n#include \"gpu/${base}.h\"\n")
  else()
    file(WRITE ${src} "#include \"${base}.h\"\n#include \"${base}.h\"\n")
  endif()
  list(APPEND HEADER_SOURCES ${src})
endforeach()
add_library(strata_headers_alone OBJECT ${HEADER_SOURCES})
target_include_directories(strata_headers_alone PRIVATE ${CMAKE_SOURCE_DIR}/core
                           ${CMAKE_SOURCE_DIR}/glue ${GLAD_DIR}/include ${EXR_INCLUDE_DIRS})
# The CPU headers must not reach for GL.
file(GLOB STRATA_CPU_SOURCES ${CMAKE_SOURCE_DIR}/core/*.c ${CMAKE_SOURCE_DIR}/core/*.h)
foreach(f ${STRATA_CPU_SOURCES})
  file(READ ${f} text)
  if(text MATCHES "#include [<\"](glad|GL|EGL|GLFW|gpu/)")
    message(FATAL_ERROR "${f} is part of the GL-free core but includes GL")
  endif()
endforeach()
add_dependencies(strata_headers_alone strata_glad)

add_test(NAME test_cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:strata>)
set_tests_properties(test_cli PROPERTIES TIMEOUT 600)

add_executable(exrtool exrtool.c testutil.c)
target_link_libraries(exrtool PRIVATE strata_core)
set_tests_properties(test_cli PROPERTIES ENVIRONMENT
  "EXRTOOL=$<TARGET_FILE:exrtool>;SHADERS=${CMAKE_SOURCE_DIR}/shaders")

# The GPU search without the level atlas (the path of the largest maps).
add_test(NAME test_gpu_no_atlas COMMAND test_gpu --no-atlas)
set_tests_properties(test_gpu_no_atlas PROPERTIES TIMEOUT 600)
add_test(NAME test_gpu_pages COMMAND test_gpu --pages)
set_tests_properties(test_gpu_pages PROPERTIES TIMEOUT 600)

# The editor's context backend: a real GLFW window under a virtual X display.
find_program(XVFB_RUN xvfb-run REQUIRED)
add_executable(test_glfw test_glfw.c)
target_link_libraries(test_glfw PRIVATE strata_glfw PkgConfig::CMOCKA)
add_test(NAME test_glfw COMMAND ${XVFB_RUN} -a $<TARGET_FILE:test_glfw>)
# Mesa's GLX driver leaks inside modules it unloads at exit, where no
# suppression can name them: leak checking (only) is off for this test.
set_tests_properties(test_glfw PROPERTIES TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

# The editor in a real window under Xvfb; files are dropped on it by the
# XDND protocol, as a file manager drops them.
find_program(XVFB Xvfb REQUIRED)
pkg_check_modules(X11 REQUIRED IMPORTED_TARGET x11)
add_executable(xdnd_drop xdnd_drop.c)
target_link_libraries(xdnd_drop PRIVATE PkgConfig::X11)
add_test(NAME test_editor COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_editor.sh $<TARGET_FILE:strata>)
set_tests_properties(test_editor PROPERTIES TIMEOUT 600
  ENVIRONMENT "EXRTOOL=$<TARGET_FILE:exrtool>;XDND_DROP=$<TARGET_FILE:xdnd_drop>;ASAN_OPTIONS=detect_leaks=0")

# The Godot export in the real engine (godot3 under Xvfb).
add_executable(godot_check godot_check.c testutil.c)
target_link_libraries(godot_check PRIVATE strata_core)
add_test(NAME test_godot COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_godot.sh $<TARGET_FILE:strata>
         $<TARGET_FILE:godot_check>)
set_tests_properties(test_godot PROPERTIES TIMEOUT 600 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

# Every shader, in every variant, through the strict reference compiler.
add_executable(glsl_sources glsl_sources.c)
target_link_libraries(glsl_sources PRIVATE strata_gpu)
target_include_directories(glsl_sources PRIVATE ${CMAKE_SOURCE_DIR}/core)
add_test(NAME test_glsl COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_glsl.sh $<TARGET_FILE:strata>
         $<TARGET_FILE:glsl_sources>)
set_tests_properties(test_glsl PROPERTIES TIMEOUT 600)

# strata bench --quick: every experiment on small inputs, CSVs and charts.
add_test(NAME bench_quick COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_quick.sh $<TARGET_FILE:strata>)
set_tests_properties(bench_quick PROPERTIES TIMEOUT 600)

# The GPU soak, short: 300 random strokes, undos and redos on a seams map,
# every GPU pyramid compared with the CPU's after each.
add_test(NAME bench_soak COMMAND strata bench soak --strokes 300 --size 96x80)
set_tests_properties(bench_soak PROPERTIES TIMEOUT 600)

# Fuzz targets. With STRATA_FUZZ (clang) they are libFuzzer binaries that
# scripts/fuzz.sh runs for a bounded time; in every other build the same
# targets replay the seed corpus and the regression inputs under ctest.
foreach(t exr image import script preset args cli)
  set(srcs fuzz/fuzz_${t}.c fuzz/fuzz_util.c)

  if(STRATA_FUZZ)
    add_executable(fuzz_${t} ${srcs})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(fuzz_${t} ${srcs} fuzz/replay_main.c)
    file(GLOB inputs ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t}/* ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regress/${t}/*)
    add_test(NAME fuzz_replay_${t} COMMAND fuzz_${t} ${inputs})
    set_tests_properties(fuzz_replay_${t} PROPERTIES TIMEOUT 600)
  endif()
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_SOURCE_DIR}/core ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
  target_link_libraries(fuzz_${t} PRIVATE strata_cli)
  target_include_directories(fuzz_${t} PRIVATE ${STB_INCLUDE_DIR})
endforeach()
