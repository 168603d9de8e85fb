#pragma once
// Test helpers: a child `cocarry serve` process and a blocking HTTP client (Beast).

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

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

namespace cocarry::carry_it {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The server under test: `cocarry serve` from COCARRY_BIN_DIR.
inline std::string server_binary() { return std::string(COCARRY_BIN_DIR) + "/cocarry"; }

// A child process with stdout on a pipe; killed and reaped by the destructor, and by
// the kernel (PR_SET_PDEATHSIG) if the test dies first.
class ServerProcess {
 public:
  explicit ServerProcess(const fs::path& data_dir) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    const pid_t parent = getpid();
    const std::string binary = server_binary();
    const std::string data = data_dir.string();
    const std::string log = (data_dir.parent_path() / (data_dir.filename().string() + ".log")).string();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      dup2(fds[1], STDOUT_FILENO);
      const int err = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (err >= 0) dup2(err, STDERR_FILENO);
      close(fds[0]);
      close(fds[1]);
      const char* argv[] = {binary.c_str(), "serve",      "--listen", "127.0.0.1:0",
                            "--data",       data.c_str(), nullptr};
      execv(binary.c_str(), const_cast<char**>(argv));
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
    const std::string line = read_line(std::chrono::seconds(30));
    const auto colon = line.rfind(':');
    if (line.rfind("http://", 0) != 0 || colon == std::string::npos)
      throw std::runtime_error("server did not print its URL, got '" + line + "'");
    port_ = line.substr(colon + 1);
  }
  ~ServerProcess() {
    if (!reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_);
  }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  const std::string& port() const { return port_; }

  // Sends sig and waits for the exit; returns the exit code (-signal when killed).
  int stop(int sig, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    kill(pid_, sig);
    const auto until = Clock::now() + timeout;
    int status = 0;
    while (Clock::now() < until) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    throw std::runtime_error("server did not exit in time");
  }

 private:
  std::string read_line(std::chrono::milliseconds timeout) {
    const auto until = Clock::now() + timeout;
    std::string line;
    while (Clock::now() < until) {
      pollfd p{out_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char c = 0;
      if (read(out_, &c, 1) != 1) break;
      if (c == '\n') return line;
      line += c;
    }
    return line;
  }

  pid_t pid_ = -1;
  int out_ = -1;
  bool reaped_ = false;
  std::string port_;
};

struct Reply {
  int status = 0;
  std::string content_type;
  std::string location;
  std::string body;
  nlohmann::json json() const { return nlohmann::json::parse(body); }
};

// One request on a fresh connection.
inline Reply request(const std::string& port, const std::string& method, const std::string& target,
                     const std::string& body = "", const std::string& content_type = "application/json") {
  namespace beast = boost::beast;
  namespace http = beast::http;
  boost::asio::io_context io;
  boost::asio::ip::tcp::resolver resolver(io);
  beast::tcp_stream stream(io);
  stream.expires_after(std::chrono::seconds(20));
  stream.connect(resolver.resolve("127.0.0.1", port));
  http::request<http::string_body> req(http::string_to_verb(method), target, 11);
  req.set(http::field::host, "127.0.0.1");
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
  return {static_cast<int>(res.result_int()), std::string(res[http::field::content_type]),
          std::string(res[http::field::location]), res.body()};
}

inline fs::path temp_dir(const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("cocarry_carry_it_" + tag + "_" + std::to_string(getpid()) + "_" +
                                   std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  return dir;
}

}  // namespace cocarry::carry_it
