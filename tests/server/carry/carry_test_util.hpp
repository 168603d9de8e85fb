#pragma once
// Shared helpers of the carry service and route tests: a fresh data folder and a
// recorder of published hub messages.

#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "server/carry/carry_service.hpp"

namespace cocarry::server::testing {

inline std::filesystem::path fresh_dir(const std::string& tag) {
  return std::filesystem::temp_directory_path() /
         ("cocarry_" + tag + "_" + std::to_string(std::random_device{}()) + "_" + std::to_string(::getpid()));
}

struct Published {
  std::mutex mutex;
  std::vector<std::pair<std::string, std::string>> messages;
  PublishFn fn() {
    return [this](const std::string& topic, std::string text) {
      std::lock_guard lock(mutex);
      messages.emplace_back(topic, std::move(text));
    };
  }
  std::vector<std::string> on(const std::string& topic) {
    std::lock_guard lock(mutex);
    std::vector<std::string> out;
    for (const auto& [t, text] : messages)
      if (t == topic) out.push_back(text);
    return out;
  }
};

}  // namespace cocarry::server::testing
