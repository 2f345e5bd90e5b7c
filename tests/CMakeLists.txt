pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

function(strata_test name)
  add_executable(${name} ${name}.c testutil.c)
  target_link_libraries(${name} PRIVATE strata_core PkgConfig::CMOCKA)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core ${EXR_INCLUDE_DIRS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

strata_test(test_intervals)
strata_test(test_pyramid)
strata_test(test_trace)
strata_test(test_io)
strata_test(test_normals)
strata_test(test_sculpt)

# Each public header must compile on its own.
file(GLOB STRATA_HEADERS ${CMAKE_SOURCE_DIR}/core/*.h)
set(HEADER_SOURCES "")
foreach(h ${STRATA_HEADERS})
  get_filename_component(base ${h} NAME_WE)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/header_${base}.c)
  file(WRITE ${src} "#include \"${base}.h\"\n#include \"${base}.h\"\n")
  list(APPEND HEADER_SOURCES ${src})
endforeach()
add_library(strata_headers_alone OBJECT ${HEADER_SOURCES})
target_include_directories(strata_headers_alone PRIVATE ${CMAKE_SOURCE_DIR}/core)

add_test(NAME test_cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:strata>)
set_tests_properties(test_cli PROPERTIES TIMEOUT 600)

add_executable(exrtool exrtool.c)
target_link_libraries(exrtool PRIVATE strata_core)
set_tests_properties(test_cli PROPERTIES ENVIRONMENT "EXRTOOL=$<TARGET_FILE:exrtool>")
