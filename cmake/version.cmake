# Writes the header that names the version and the commit the program is built from ("0.1.0+<commit>",
# "-dirty" with changes not committed), rewriting it only when it changes. Run at every build
# (scenarios/CMakeLists.txt): -DSOURCE=<repository> -DVERSION=<project version> -DOUT=<header>.
set(commit "")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=10 WORKING_DIRECTORY ${SOURCE}
                  OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
set(full "${VERSION}")
if(commit)
  set(full "${VERSION}+${commit}")
endif()
set(text "#pragma once\n// Generated at build time by cmake/version.cmake.\n#define TRIAX_VERSION \"${full}\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
