# percal_simulation: simulated participants that play a running `percal serve` through its
# HTTP API (http_participants.h). Kept out of percal_analysis so analysis does not link
# cpp-httplib. (The types stay in namespace percal::analysis for now.)
add_library(percal_simulation http_participants.cc)
target_include_directories(percal_simulation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_simulation PUBLIC percal_analysis PRIVATE percal_common percal_measure nlohmann_json::nlohmann_json
  Threads::Threads PkgConfig::HTTPLIB)
