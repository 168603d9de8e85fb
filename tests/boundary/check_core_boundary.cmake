# The information boundary (ARCHITECTURE.md): core sees only device data. This check
# fails if any core source includes simulator, server or hardware headers, or heavy
# libraries core must not depend on, or if a core library links them.
# Inputs: -DSOURCE_DIR=<repo> -DLINK_FILE=<file listing core's link dependencies>
file(GLOB_RECURSE core_sources "${SOURCE_DIR}/core/*.hpp" "${SOURCE_DIR}/core/*.cpp" "${SOURCE_DIR}/core/*.h")
set(violations "")
foreach(source IN LISTS core_sources)
  file(STRINGS "${source}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](sim|server|hw|embree3|boost|pcl|nlohmann|sqlite3)[/.]")
  foreach(line IN LISTS includes)
    string(APPEND violations "\n  ${source}: ${line}")
  endforeach()
endforeach()
file(READ "${LINK_FILE}" links)
string(REPLACE ";" "\n" links "${links}")
string(REGEX MATCHALL "(cocarry_sim[A-Za-z_]*|cocarry_server[A-Za-z_]*|cocarry_hw[A-Za-z_]*|embree|urdfdom[A-Za-z_:]*|Boost::[A-Za-z_]*|SQLite::[A-Za-z0-9_]*|pcl_[a-z_]*)" bad_links "${links}")
foreach(link IN LISTS bad_links)
  string(APPEND violations "\n  cocarry_core links ${link}")
endforeach()
if(violations)
  message(FATAL_ERROR "core crosses the information boundary:${violations}")
endif()
list(LENGTH core_sources count)
message(STATUS "core boundary ok: ${count} sources checked")
