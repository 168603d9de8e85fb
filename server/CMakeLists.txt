# cocarry_server and the cocarry executable: CLI, HTTP/WebSocket, REST, storage.
add_library(cocarry_server STATIC)
target_link_libraries(cocarry_server PUBLIC cocarry_sim cocarry_hw cocarry_core
  Boost::boost nlohmann_json::nlohmann_json spdlog::spdlog SQLite::SQLite3 Threads::Threads)
target_sources(cocarry_server PRIVATE version_info.cpp)
add_executable(cocarry main.cpp)
target_link_libraries(cocarry PRIVATE cocarry_server)
