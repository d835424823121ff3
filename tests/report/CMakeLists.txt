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
  catch_discover_tests(test_report_browser PROPERTIES LABELS "browser" FIXTURES_REQUIRED report_pages TIMEOUT 600)
  # The live view under Xvfb (hidden tag [.view]): Simbody's visualizer on a virtual display,
  # screenshot with ImageMagick's import. On by default where the three programs are there
  # (setup.sh installs them); -DOSCLAB_TEST_VIEW=OFF leaves it out.
  option(OSCLAB_TEST_VIEW "Run the --view test under Xvfb (simbody-visualizer, xvfb-run, import)" ON)
  find_program(OSCLAB_XVFB_RUN xvfb-run)
  find_program(OSCLAB_IMPORT import)
  find_program(OSCLAB_VISUALIZER simbody-visualizer
               PATHS /usr/lib/x86_64-linux-gnu/simbody/libexec /usr/lib/aarch64-linux-gnu/simbody/libexec
                     /usr/libexec/simbody NO_DEFAULT_PATH)
  if(OSCLAB_TEST_VIEW AND (NOT OSCLAB_XVFB_RUN OR NOT OSCLAB_IMPORT OR NOT OSCLAB_VISUALIZER))
    message(STATUS "The --view test is left out: it needs xvfb-run, import (imagemagick) and simbody-visualizer (./setup.sh installs them)")
  elseif(OSCLAB_TEST_VIEW)
    add_test(NAME report.view_under_xvfb COMMAND test_report_browser "[.view]")
    set_tests_properties(report.view_under_xvfb PROPERTIES LABELS "view;browser" RUN_SERIAL ON TIMEOUT 600)
endif()
endif()
