# The web view (chuted --http-listen), label `browser`: its endpoints with
# cpp-httplib's client, and its pages in headless Chromium (test_pages.py).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
chute_test(test_web_endpoints test_web_endpoints.cc PROCESSORS 2 LABELS browser daemon)
target_link_libraries(test_web_endpoints PRIVATE chute_chuted_harness PkgConfig::HTTPLIB)
target_compile_definitions(test_web_endpoints PRIVATE CHUTED_BIN="$<TARGET_FILE:chuted>")
add_dependencies(test_web_endpoints chuted)

# Debian's chromium and chromedriver through python3-selenium; screenshots
# of every page go to build/browser-screenshots/ (CI keeps them).
add_test(NAME Browser.PagesInHeadlessChromium
  COMMAND ${CHUTE_PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_pages.py)
set_tests_properties(Browser.PagesInHeadlessChromium PROPERTIES LABELS "browser;daemon" TIMEOUT 300 PROCESSORS 2
  ENVIRONMENT "CHUTED_BIN=$<TARGET_FILE:chuted>;CHUTE_SCREENSHOTS=${PROJECT_BINARY_DIR}/browser-screenshots;PYTHONPATH=${CHUTE_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1")
