#pragma once
// Test helpers: a child `cocarry serve` process and a blocking HTTP client (Beast).

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/child_process.hpp"

namespace cocarry::carry_it {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

inline std::vector<std::string> serve_args(const fs::path& data_dir, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"serve", "--listen", "127.0.0.1:0", "--data", data_dir.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// `cocarry serve` on a free port with its data in data_dir (stderr appended to
// data_dir.log) and extra options; killed and reaped by the destructor.
class ServerProcess {
 public:
  explicit ServerProcess(const fs::path& data_dir, const std::vector<std::string>& extra = {})
      : process_(serve_args(data_dir, extra),
                 data_dir.parent_path() / (data_dir.filename().string() + ".log"),
                 /*append_stderr=*/true) {
    const std::string line = process_.read_line(std::chrono::seconds(30)).value_or("");
    const auto colon = line.rfind(':');
    if (line.rfind("http://", 0) != 0 || colon == std::string::npos)
      throw std::runtime_error("server did not print its URL, got '" + line + "'");
    port_ = line.substr(colon + 1);
  }

  const std::string& port() const { return port_; }
  pid_t pid() const { return process_.pid(); }
  // True while the process has not exited.
  bool alive() { return !process_.wait(std::chrono::milliseconds(1)).has_value(); }

  // Sends sig and waits for the exit; returns the exit code (-signal when killed).
  int stop(int sig, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    process_.signal(sig);
    if (const std::optional<int> code = process_.wait(timeout)) return *code;
    throw std::runtime_error("server did not exit in time");
  }

 private:
  it::ChildProcess process_;
  std::string port_;
};

struct Reply {
  int status = 0;
  std::string content_type;
  std::string location;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  nlohmann::json json() const { return nlohmann::json::parse(body); }
  std::string header(const std::string& name) const {
    for (const auto& [k, v] : headers)
      if (boost::beast::iequals(k, name)) return v;
    return {};
  }
};

using Headers = std::vector<std::pair<std::string, std::string>>;

// One request on a fresh connection.
inline Reply request(const std::string& port, const std::string& method, const std::string& target,
                     const std::string& body = "", const std::string& content_type = "application/json",
                     const Headers& headers = {}) {
  namespace beast = boost::beast;
  namespace http = beast::http;
  boost::asio::io_context io;
  boost::asio::ip::tcp::resolver resolver(io);
  beast::tcp_stream stream(io);
  stream.expires_after(std::chrono::seconds(20));
  stream.connect(resolver.resolve("127.0.0.1", port));
  http::request<http::string_body> req(http::string_to_verb(method), target, 11);
  req.set(http::field::host, "127.0.0.1");
  for (const auto& [name, value] : headers) req.set(name, value);
  if (!body.empty()) {
    req.set(http::field::content_type, content_type);
    req.body() = body;
  }
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64 * 1024 * 1024);
  http::read(stream, buffer, parser);
  const auto& res = parser.get();
  beast::error_code ec;
  stream.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_both, ec);
  Headers fields;
  for (const auto& f : res) fields.emplace_back(std::string(f.name_string()), std::string(f.value()));
  return {static_cast<int>(res.result_int()), std::string(res[http::field::content_type]),
          std::string(res[http::field::location]), res.body(), std::move(fields)};
}

inline fs::path temp_dir(const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("cocarry_carry_it_" + tag + "_" + std::to_string(getpid()) + "_" +
                                   std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  return dir;
}

}  // namespace cocarry::carry_it
