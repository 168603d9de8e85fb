# Browser test of the dashboard: Debian's chromium driven by playwright-core (a
# devDependency of web/, installed by deploy/setup.sh) against the real `cocarry serve`.
# Screenshots go to build/artifacts/browser/.
find_program(COCARRY_NODE node)
find_program(COCARRY_CHROMIUM NAMES chromium chromium-browser)
if(NOT COCARRY_NODE OR NOT COCARRY_CHROMIUM)
  message(WARNING "node or chromium not found (deploy/setup.sh installs them): browser_dashboard is not registered")
  return()
endif()
add_test(NAME browser_dashboard
  COMMAND ${COCARRY_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_test.mjs
          --cocarry $<TARGET_FILE:cocarry>
          --web ${COCARRY_SOURCE_DIR}/web
          --chromium ${COCARRY_CHROMIUM}
          --out ${CMAKE_BINARY_DIR}/artifacts/browser)
set_tests_properties(browser_dashboard PROPERTIES ${COCARRY_TEST_CORE} LABELS "browser;integration" TIMEOUT 900)
