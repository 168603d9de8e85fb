#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "server/static_files.hpp"

namespace fs = std::filesystem;
using cocarry::server::mime_type;
using cocarry::server::resolve_static_path;

namespace {

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// base/web is the root; base/outside holds what must never be served.
class StaticFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() / ("cocarry_static_" + std::to_string(std::random_device{}()));
    write(base_ / "web/index.html", "root");
    write(base_ / "web/app.js", "js");
    write(base_ / "web/a b.txt", "space");
    write(base_ / "web/sub/index.html", "sub");
    write(base_ / "web/.hidden", "hidden");
    write(base_ / "web/empty/keep.txt", "x");
    write(base_ / "outside/secret.txt", "secret");
    write(base_ / "web-sibling/secret.txt", "sibling");
    fs::create_symlink(base_ / "outside/secret.txt", base_ / "web/link_out.txt");
    fs::create_directory_symlink(base_ / "outside", base_ / "web/linkdir");
    fs::create_symlink("app.js", base_ / "web/link_in.js");
    root_ = fs::canonical(base_ / "web");
  }
  void TearDown() override { fs::remove_all(base_); }
  fs::path base_, root_;
};

struct Hostile {
  const char* target;
  int status;
};

TEST_F(StaticFilesTest, RefusesHostileTargets) {
  const Hostile table[] = {
      {"/../outside/secret.txt", 400},
      {"/..", 400},
      {"/sub/../../outside/secret.txt", 400},
      {"/./index.html", 400},
      {"/%2e%2e/outside/secret.txt", 400},
      {"/%2E%2E/outside/secret.txt", 400},
      {"/.%2e/outside/secret.txt", 400},
      {"/..%2foutside%2fsecret.txt", 400},
      {"/..%2Foutside/secret.txt", 400},
      {"/%2e%2e%2f%2e%2e%2fetc%2fpasswd", 400},
      {"/..\\outside\\secret.txt", 400},
      {"/%5c..%5coutside%5csecret.txt", 400},
      {"/sub/..%5c..%5coutside/secret.txt", 400},
      {"/index.html%00.png", 400},
      {"/%00", 400},
      {"/%252e%252e/outside/secret.txt", 400},
      {"/%25", 400},
      {"/%", 400},
      {"/%2", 400},
      {"/%zz", 400},
      {"/%0d%0aSet-Cookie:%20x", 400},
      {"/\x01", 400},
      {"outside/secret.txt", 400},
      {"", 400},
      {"http://example.com/index.html", 400},
      {"//etc/passwd", 404},
      {"/etc/passwd", 404},
      {"/../web-sibling/secret.txt", 400},
      {"/.hidden", 404},
      {"/%2ehidden", 404},
      {"/link_out.txt", 404},
      {"/linkdir/secret.txt", 404},
      {"/linkdir", 404},
      {"/%c0%ae%c0%ae/outside/secret.txt", 404},
      {"/missing.html", 404},
      {"/empty/", 404},
  };
  for (const auto& h : table) {
    SCOPED_TRACE(std::string("target: ") + h.target);
    const auto r = resolve_static_path(root_, h.target);
    EXPECT_EQ(r.status, h.status) << r.reason;
    EXPECT_TRUE(r.file.empty());
  }
}

TEST_F(StaticFilesTest, ServesFilesInsideTheRoot) {
  const std::pair<const char*, const char*> table[] = {
      {"/", "index.html"},
      {"/index.html", "index.html"},
      {"/index.html?v=2#top", "index.html"},
      {"/app.js", "app.js"},
      {"/a%20b.txt", "a b.txt"},
      {"/sub/", "sub/index.html"},
      {"/sub", "sub/index.html"},
      {"//sub//index.html", "sub/index.html"},
      {"/link_in.js", "app.js"},
  };
  for (const auto& [target, file] : table) {
    SCOPED_TRACE(std::string("target: ") + target);
    const auto r = resolve_static_path(root_, target);
    ASSERT_EQ(r.status, 200) << r.reason;
    EXPECT_EQ(r.file, root_ / file);
  }
}

TEST(MimeType, ByExtension) {
  EXPECT_EQ(mime_type("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(mime_type("APP.JS"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mime_type("style.css"), "text/css; charset=utf-8");
  EXPECT_EQ(mime_type("a.json"), "application/json");
  EXPECT_EQ(mime_type("rgb.png"), "image/png");
  EXPECT_EQ(mime_type("icon.svg"), "image/svg+xml");
  EXPECT_EQ(mime_type("mod.wasm"), "application/wasm");
  EXPECT_EQ(mime_type("README"), "application/octet-stream");
  EXPECT_EQ(mime_type("archive.tar.zst"), "application/octet-stream");
}

}  // namespace
