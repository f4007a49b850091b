# chuted's read-only web view (--http-listen): library chute_http.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Debian's libjs-chart.js; read by chuted when it starts (the .deb depends on it).
set(CHUTE_CHART_JS /usr/share/javascript/chart.js/chart.min.js CACHE FILEPATH "Chart.js that the web view serves")

set(assets
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/app.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/plots.js
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/style.css)
# A list would not survive the command line: the files go comma-separated.
list(JOIN assets "," asset_list)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc -DASSETS=${asset_list}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${assets} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the web view's files"
  VERBATIM)

add_library(chute_http STATIC
  event_stream.cc
  http_status.cc
  json_api.cc
  web_server.cc
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cc)
target_include_directories(chute_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(chute_http PUBLIC chute_grpc chute_jobs chute_core PRIVATE chute_common PkgConfig::HTTPLIB spdlog::spdlog)
target_compile_options(chute_http PRIVATE ${CHUTE_WARNINGS})
target_compile_definitions(chute_http PRIVATE CHUTE_CHART_JS="${CHUTE_CHART_JS}")
