cmake_minimum_required(VERSION 3.20)
project(strata VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(STRATA_ASAN  "Build with AddressSanitizer" OFF)
option(STRATA_UBSAN "Build with UndefinedBehaviorSanitizer" OFF)
option(STRATA_TESTS "Build the test suite" ON)
option(STRATA_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(STRATA_ALLOC_FAIL "Let tests make any one allocation fail (st_alloc_fail_at)" OFF)
option(STRATA_WERROR "Treat compiler warnings as errors (the test script sets it)" OFF)

# The CPU trace methods mirror the shaders operation by operation; a fused
# multiply-add would make CPU and GPU round differently for no gain.
add_compile_options(-Wall -Wextra -ffp-contract=off)
if(STRATA_WERROR)
  add_compile_options(-Werror)
endif()
if(STRATA_ASAN)
  add_compile_options(-fsanitize=address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()
if(STRATA_FUZZ)
  # everything gets coverage for the fuzzers; the targets link libFuzzer
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(STRATA_UBSAN)
  add_compile_options(-fsanitize=undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(EXR REQUIRED IMPORTED_TARGET OpenEXR)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(TIFF REQUIRED IMPORTED_TARGET libtiff-4)
find_path(STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_library(M_LIBRARY m)

# The GL 3.3 core loader, generated at build time from the Khronos XML that
# Debian's python3-glad ships (--reproducible: nothing is fetched).
find_program(GLAD glad REQUIRED)
set(GLAD_DIR ${CMAKE_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${GLAD_DIR}/src/gl.c ${GLAD_DIR}/include/glad/gl.h
  COMMAND ${GLAD} --api gl:core=3.3 --extensions= --out-path ${GLAD_DIR} --quiet --reproducible c
  COMMENT "Generating the GL 3.3 core loader with glad")
add_library(strata_glad STATIC ${GLAD_DIR}/src/gl.c)
target_include_directories(strata_glad PUBLIC ${GLAD_DIR}/include)
target_link_libraries(strata_glad PUBLIC ${CMAKE_DL_LIBS})
set_target_properties(strata_glad PROPERTIES C_CLANG_TIDY "")

# Shaders are embedded in the binary.
file(GLOB SHADER_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.vert ${CMAKE_SOURCE_DIR}/shaders/*.frag
     ${CMAKE_SOURCE_DIR}/shaders/*.glsl)
set(SHADERS_C ${CMAKE_BINARY_DIR}/shaders_embedded.c)
add_custom_command(
  OUTPUT ${SHADERS_C}
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR}/shaders -DOUT=${SHADERS_C}
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${SHADER_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding shaders")

# The CPU core: no GL anywhere in it.
add_library(strata_core STATIC
  core/result.c
  core/progress.c
  core/alloc.c
  core/parse.c
  core/map.c
  core/intervals.c
  core/smooth.c
  core/leaf.c
  core/pyramid.c
  core/trace.c
  core/view.c
  core/normals.c
  core/scenes.c
  core/afile.c
  core/io_exr.c
  core/io_exr_write.c
  core/io_image.c
  core/image.c
  core/io.c
  core/io_raw.c
  core/io_tiff.c
  core/text.c
  core/import.c
  core/export.c
  core/brush.c
  core/tiles.c
  core/history.c
  core/stroke.c
  core/doc.c
)
target_include_directories(strata_core PUBLIC core)
if(STRATA_ALLOC_FAIL)
  target_compile_definitions(strata_core PRIVATE STRATA_ALLOC_FAIL=1)
endif()
target_compile_definitions(strata_core PRIVATE STRATA_SOURCE_BRUSHES="${CMAKE_SOURCE_DIR}/brushes")
target_include_directories(strata_core PRIVATE ${STB_INCLUDE_DIR} ${EXR_INCLUDE_DIRS})
# Only OpenEXRCore is used; the C++ libraries pkg-config lists are not linked.
find_library(EXRCORE_LIBRARY NAMES OpenEXRCore OpenEXRCore-3_1 REQUIRED)
target_link_libraries(strata_core PUBLIC Threads::Threads ${EXRCORE_LIBRARY} PkgConfig::PNG PkgConfig::TIFF ${STB_LIBRARY} ${M_LIBRARY})

# The GPU half: GL 3.3 core through glad, the embedded shaders, and the GPU
# mirror of a document. It never creates a context (glue/ does).
add_library(strata_gpu STATIC
  core/gpu/context.c
  core/gpu/shader.c
  core/gpu/gpu.c
  core/gpu/target.c
  core/gpu/pyramid_gpu.c
  core/gpu/search_gpu.c
  core/gpu/render.c
  core/gpu/engine.c
  core/gpu/godot.c
  core/gpu/godot_shader.c
  core/gpu/frame.c
  core/gpu/normals_gpu.c
  core/gpu/gpu_doc.c
  ${SHADERS_C}
)
target_link_libraries(strata_gpu PUBLIC strata_core strata_glad)

# Headless GL contexts (OSMesa, EGL): glue outside the core.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
add_library(strata_headless STATIC glue/headless.c)
target_include_directories(strata_headless PUBLIC glue)
target_link_libraries(strata_headless PUBLIC strata_gpu PkgConfig::OSMESA PkgConfig::EGL)

# The GLFW window context, for the editor.
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
add_library(strata_glfw STATIC glue/glfw_context.c)
target_include_directories(strata_glfw PUBLIC glue)
target_link_libraries(strata_glfw PUBLIC strata_gpu PkgConfig::GLFW)

# The three programs of the one binary: the command line, the benchmarks and
# the editor, on a room of their own below them: options/, the option tables
# every program uses and what the programs share (strata_args). Each
# program's entry point is in its own folder's header (bench.h, edit.h);
# strata_cli holds the command table and the headless commands.
add_library(strata_args STATIC options/args.c)
target_include_directories(strata_args PUBLIC options)
target_link_libraries(strata_args PUBLIC strata_headless)

add_library(strata_bench STATIC bench/main.c bench/csv.c bench/bench.c bench/report.c
            bench/soak.c bench/scale.c bench/views.c)
target_include_directories(strata_bench PUBLIC bench)
target_link_libraries(strata_bench PRIVATE strata_args)
target_compile_definitions(strata_bench PRIVATE STRATA_BENCH_DIR="${CMAKE_SOURCE_DIR}/bench")

# The editor's document session needs no window: test_session drives it
# on a headless context.
add_library(strata_session STATIC editor/session.c)
target_include_directories(strata_session PUBLIC editor)
target_link_libraries(strata_session PUBLIC strata_gpu)
foreach(f editor/session.c editor/session.h)
  file(READ ${CMAKE_SOURCE_DIR}/${f} text)
  if(text MATCHES "#include [<\"](GLFW|glfw_context|editor\\.h|ui\\.h)")
    message(FATAL_ERROR "${f} is the editor's session, which needs no window, but includes one")
  endif()
endforeach()

add_library(strata_editor STATIC editor/editor.c editor/input.c editor/panel.c editor/loading.c
            editor/ui.c editor/dialog.c)
target_include_directories(strata_editor PRIVATE ${STB_INCLUDE_DIR})
target_include_directories(strata_editor INTERFACE editor)
target_link_libraries(strata_editor PRIVATE strata_args strata_glfw strata_session)

add_library(strata_cli STATIC
  cli/commands.c
  cli/cmd_new.c
  cli/cmd_info.c
  cli/cmd_pyramid.c
  cli/cmd_trace.c
  cli/cmd_export.c
  cli/cmd_sculpt.c
  cli/cmd_render.c
)
target_include_directories(strata_cli PUBLIC cli)
target_link_libraries(strata_cli PUBLIC strata_args strata_bench strata_editor)

add_executable(strata cli/main.c)
target_link_libraries(strata PRIVATE strata_cli)

# The man page, docs/strata.1, is `strata --man`: made from the option tables
# that `strata CMD --help` prints. `cmake --build BUILD --target man`
# regenerates it, `--target check-man` fails when it is out of date (as
# tests/test_cli.sh does), and `cmake --install` installs it.
include(GNUInstallDirs)
foreach(mode write check)
  set(target man)
  if(mode STREQUAL "check")
    set(target check-man)
  endif()
  add_custom_target(${target}
    COMMAND ${CMAKE_COMMAND} -DSTRATA=$<TARGET_FILE:strata> -DMAN=${CMAKE_SOURCE_DIR}/docs/strata.1
            -DMODE=${mode} -P ${CMAKE_SOURCE_DIR}/cmake/strata_man.cmake
    COMMENT "docs/strata.1 from strata --man (${mode})"
    VERBATIM)
  add_dependencies(${target} strata)
endforeach()
install(FILES docs/strata.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

if(STRATA_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
