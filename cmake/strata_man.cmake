# docs/strata.1 is the output of `strata --man`, the man page made from the
# same option tables as `strata CMD --help`.
#   cmake -DSTRATA=path/to/strata -DMAN=docs/strata.1 -DMODE=write -P strata_man.cmake
# writes it (only when it changed); MODE=check fails when it is out of date.
# The build's targets: `man` (write) and `check-man` (check); tests/test_cli.sh
# checks it too.
execute_process(COMMAND ${STRATA} --man OUTPUT_VARIABLE text RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "'${STRATA} --man' failed (${rc})")
endif()
if(MODE STREQUAL "write")
  file(WRITE ${MAN}.tmp "${text}")
  file(COPY_FILE ${MAN}.tmp ${MAN} ONLY_IF_DIFFERENT)
  file(REMOVE ${MAN}.tmp)
else()
  set(old "")
  if(EXISTS ${MAN})
    file(READ ${MAN} old)
  endif()
  if(NOT old STREQUAL text)
    message(FATAL_ERROR "${MAN} is out of date with the option tables: regenerate it with "
            "'cmake --build BUILD --target man' (or 'strata --man > docs/strata.1') and "
            "commit it")
  endif()
endif()
