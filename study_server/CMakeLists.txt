# percal_study_server: HTTP server (cpp-httplib), SQLite schema, assignment, sentinels,
# group-committed answers, admin, export; the web client is static files in web/.
add_library(percal_study_server
  schema.cc
  study_config.cc
  served_stimulus_set.cc
  assignment_index.cc
  answer_writer_state.cc
  study_store.cc
  study_store_assignment.cc
  study_store_answers.cc
  study_store_admin.cc
  wal_checkpointer.cc
  wal_syncer.cc
  wrapping_vfs.cc
  wal_write_coalescing_vfs.cc
  answer_committer.cc
  answers_export.cc
  utf8_text.cc
  client_address.cc
  submit_url.cc
  response_clock.cc
  keep_alive_server.cc
  study_server.cc
  point_picker.cc)
target_include_directories(percal_study_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_study_server PUBLIC percal_common percal_storage SQLite::SQLite3 PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
# The SQLite VFS shims define the same file-method names (Close, Write, ...) in anonymous
# namespaces: one unity batch cannot hold both, so the smaller one compiles alone.
set_source_files_properties(wal_write_coalescing_vfs.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
