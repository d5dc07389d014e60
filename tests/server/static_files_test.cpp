// The dashboard's files (static_files.h): what is served, with which type,
// and that nothing outside the three served directories is reachable.

#include "sightline/server/static_files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace sightline::server {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

class StaticFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sightline_static_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    root_ = dir_ / "web";
    write(root_ / "index.html", "<!doctype html><title>x</title>");
    write(root_ / "src" / "app.js", "export const a = 1;");
    write(root_ / "src" / "style.css", "body{}");
    write(root_ / "src" / "notes.txt", "not a dashboard type");
    write(root_ / "src" / ".hidden.js", "secret");
    write(root_ / "package.json", "{}");
    write(root_ / "node_modules" / "three" / "build" / "three.module.js", "export {};");
    write(root_ / "node_modules" / "three" / "examples" / "jsm" / "controls" / "Orbit.js", "//");
    write(root_ / "node_modules" / "three" / "package.json", "{}");
    write(root_ / "node_modules" / "other" / "index.js", "//");
    write(dir_ / "outside.js", "outside the root");
    fs::create_symlink(dir_ / "outside.js", root_ / "src" / "escape.js");
    write(root_ / "src" / "big.js", std::string(2048, 'x'));
  }
  void TearDown() override { fs::remove_all(dir_); }

  HttpResponse get(const StaticFiles& files, const std::string& target,
                   const std::string& method = "GET") {
    HttpRequest r;
    r.method = method;
    r.target = target;
    EXPECT_TRUE(StaticFiles::serves(target)) << target;
    return files.handle(r);
  }

  fs::path dir_;
  fs::path root_;
};

TEST_F(StaticFilesTest, ServesThePageItsModulesAndThreeWithTheirTypes) {
  auto files = StaticFiles::open({.root = root_, .max_file_bytes = 1024});
  ASSERT_TRUE(files.ok()) << files.error().message;
  EXPECT_TRUE(files->has_three());
  for (const char* t : {"/", "/index.html", "/?token=x"}) {
    const HttpResponse r = get(*files, t);
    EXPECT_EQ(r.status, 200) << t;
    EXPECT_EQ(r.content_type, "text/html; charset=utf-8");
    EXPECT_EQ(r.body, "<!doctype html><title>x</title>");
    EXPECT_EQ(r.cache_control, "no-cache");
  }
  EXPECT_EQ(get(*files, "/src/app.js").content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(get(*files, "/src/app.js").body, "export const a = 1;");
  EXPECT_EQ(get(*files, "/src/style.css").content_type, "text/css; charset=utf-8");
  EXPECT_EQ(get(*files, "/vendor/three/build/three.module.js").status, 200);
  EXPECT_EQ(get(*files, "/vendor/three/examples/jsm/controls/Orbit.js").status, 200);
  EXPECT_EQ(get(*files, "/src/app.js", "POST").status, 405);
  EXPECT_EQ(get(*files, "/src/app.js", "POST").allow, "GET");
}

TEST_F(StaticFilesTest, NothingElseIsReachable) {
  auto files = StaticFiles::open({.root = root_, .max_file_bytes = 1024});
  ASSERT_TRUE(files.ok());
  for (const char* t :
       {"/src/../package.json", "/src/%2e%2e/package.json", "/src/.hidden.js", "/src//app.js",
        "/src/", "/src/notes.txt", "/src/escape.js", "/src/big.js", "/src/missing.js",
        "/src/app.js\\..", "/vendor/three/package.json", "/vendor/three/build/../package.json",
        "/vendor/other/index.js", "/vendor/three/", "/favicon.ico"}) {
    EXPECT_EQ(get(*files, t).status, 404) << t;
  }
  // Everything else is the REST API's.
  for (const char* t : {"/api/v1/agents", "/healthz", "/metrics", "/package.json"}) {
    EXPECT_FALSE(StaticFiles::serves(t)) << t;
  }
}

TEST_F(StaticFilesTest, ARootWithoutAPageIsAnError) {
  auto files = StaticFiles::open({.root = dir_ / "nowhere"});
  ASSERT_FALSE(files.ok());
  EXPECT_NE(files.error().message.find("index.html"), std::string::npos);
  fs::remove(root_ / "index.html");
  EXPECT_FALSE(StaticFiles::open({.root = root_}).ok());
  write(root_ / "index.html", "x");
  fs::remove_all(root_ / "node_modules");
  auto without_three = StaticFiles::open({.root = root_});
  ASSERT_TRUE(without_three.ok());
  EXPECT_FALSE(without_three->has_three());
  EXPECT_EQ(get(*without_three, "/vendor/three/build/three.module.js").status, 404);
}

}  // namespace
}  // namespace sightline::server
