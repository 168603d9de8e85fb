# Integration tests: start the real cocarry binary and talk to it over sockets.
cocarry_test(test_integration_server
  test_serve.cpp
  LIBS Boost::boost nlohmann_json::nlohmann_json Threads::Threads
  LABELS integration)
# ctest must never run a stale server binary.
add_dependencies(test_integration_server cocarry)
add_subdirectory(carry)
