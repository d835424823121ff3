# The lab report's tests: the page's parts (test_report), and reports opened in headless
# Chromium (test_report_browser: Debian's chromium, a test dependency setup.sh installs).
find_package(nlohmann_json 3 REQUIRED)
add_executable(test_report test_page.cpp test_animation.cpp)
target_link_libraries(test_report PRIVATE osclab_report osclab_lua osclab_test_main osclab_warnings)
catch_discover_tests(test_report)

if(TARGET osclab)
  find_package(PNG REQUIRED)
  add_executable(test_report_browser test_browser.cpp browser.cpp)
  target_link_libraries(test_report_browser PRIVATE osclab_test_main nlohmann_json::nlohmann_json PNG::PNG osclab_warnings)
  target_compile_definitions(test_report_browser PRIVATE
    OSCLAB_EXE="$<TARGET_FILE:osclab>"
    OSCLAB_SOURCE_TREE="${PROJECT_SOURCE_DIR}"
    OSCLAB_REPORT_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
    OSCLAB_REPORT_PAGES="${CMAKE_CURRENT_BINARY_DIR}/pages"
    OSCLAB_SCREENSHOT_DIR="${PROJECT_BINARY_DIR}/screenshots")
  add_dependencies(test_report_browser osclab)
  # The pages are made once per test run (lab 03 twice, ~5 s), before any browser test.
  add_test(NAME report.pages COMMAND test_report_browser "[.pages]")
  set_tests_properties(report.pages PROPERTIES FIXTURES_SETUP report_pages LABELS "browser")
  catch_discover_tests(test_report_browser PROPERTIES LABELS "browser" FIXTURES_REQUIRED report_pages TIMEOUT 120)
  # The live view under Xvfb (hidden tag [.view]): on demand only, -DOSCLAB_TEST_VIEW=ON. On this
  # loaded 2-core machine about one run in two lost the visualizer's connection right after its
  # first frame (osclab then died of SIGPIPE, now ignored), so it is not yet part of the suite.
  option(OSCLAB_TEST_VIEW "Run the --view test under Xvfb (simbody-visualizer, xvfb-run, import)" OFF)
  if(OSCLAB_TEST_VIEW)
    add_test(NAME report.view_under_xvfb COMMAND test_report_browser "[.view]")
    set_tests_properties(report.view_under_xvfb PROPERTIES LABELS "view" RUN_SERIAL ON TIMEOUT 180)
  endif()
endif()
