# percal_simulation: simulated participants for percal_analysis's observer model
# (analysis/simulated_observers.h): the fake study's export and database (simulated_export.h)
# and participants that play a running `percal serve` through its HTTP API
# (http_participants.h), and a simulated design as a stimulus set (simulated_stimulus_set.h).
# Kept out of percal_analysis so analysis neither links cpp-httplib nor writes study files.
add_library(percal_simulation simulated_export.cc simulated_stimulus_set.cc http_participants.cc)
target_include_directories(percal_simulation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_simulation PUBLIC percal_analysis PRIVATE percal_common percal_measure percal_storage
  nlohmann_json::nlohmann_json Threads::Threads PkgConfig::HTTPLIB)
