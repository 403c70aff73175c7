# percal_storage: the checked RAII wrapper over SQLite (sqlite_database.h) that the study
# server, analysis and the simulated study database share. Depends on SQLite only.
add_library(percal_storage sqlite_database.cc)
target_include_directories(percal_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_storage PUBLIC SQLite::SQLite3)
