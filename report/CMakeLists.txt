# The lab report (report.html): what a run keeps for it (animation.cpp, in the worker) and the
# page (page.cpp), with its script and style from assets/ embedded as C++ strings.
find_package(nlohmann_json 3 REQUIRED)
set(asset_cpp "${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp")
set(asset_text "// Generated from report/assets/ by report/CMakeLists.txt: do not edit.\nnamespace osclab::report {\n")
foreach(pair "kReportScript;report.js" "kReportStyle;report.css")
  list(GET pair 0 symbol)
  list(GET pair 1 file)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/assets/${file}" content)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/assets/${file}")
  string(APPEND asset_text "extern const char* const ${symbol};\nconst char* const ${symbol} = R\"osclab_asset(${content})osclab_asset\";\n")
endforeach()
string(APPEND asset_text "}  // namespace osclab::report\n")
file(WRITE "${asset_cpp}.tmp" "${asset_text}")
configure_file("${asset_cpp}.tmp" "${asset_cpp}" COPYONLY)

add_library(osclab_report STATIC animation.cpp page.cpp "${asset_cpp}")
target_include_directories(osclab_report PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(osclab_report PUBLIC osclab_engine nlohmann_json::nlohmann_json PRIVATE osclab_warnings)
