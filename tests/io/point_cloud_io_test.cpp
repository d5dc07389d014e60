// Point cloud files: formats, round trips, and damaged files (never a crash).
#include "sightline/io/point_cloud_io.h"

#include <bzlib.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace sightline::io {
namespace {

namespace fs = std::filesystem;

class PointCloudIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sightline_io_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static std::string bz2(const std::string& text) {
    std::string out(text.size() + text.size() / 100 + 600, '\0');
    unsigned int len = static_cast<unsigned int>(out.size());
    EXPECT_EQ(BZ2_bzBuffToBuffCompress(out.data(), &len, const_cast<char*>(text.data()),
                                       static_cast<unsigned int>(text.size()), 9, 0, 0),
              BZ_OK);
    out.resize(len);
    return out;
  }
  fs::path dir_;
};

TEST_F(PointCloudIo, TextParsingAcceptsCommonVariants) {
  auto r = parse_xyz_text("# header\n1 2 3\r\n  -4.5e-1\t+5 6 intensity\n\n7,8,9\n", "t");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->size(), 3u);
  EXPECT_EQ((*r)[1], core::Vec3f(-0.45f, 5.0f, 6.0f));
  EXPECT_EQ((*r)[2], core::Vec3f(7, 8, 9));
  EXPECT_TRUE(parse_xyz_text("", "t")->empty());
}

TEST_F(PointCloudIo, TextParsingNamesTheLineOfAMalformedNumber) {
  auto r = parse_xyz_text("1 2 3\n4 5 6\n7 8e 9\n", "scan.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "scan.txt:3: malformed number '8e'");
  EXPECT_EQ(parse_xyz_text("1 2\n", "s").error().message,
            "s:1: expected 3 numbers (x y z), found 2");
  EXPECT_EQ(parse_xyz_text("1 2 3\n4 5 6\n", "s", 1).error().code, core::ErrorCode::kParse);
}

TEST_F(PointCloudIo, Bzip2TextLoadsIncludingConcatenatedStreams) {
  const fs::path one = write("one.xyz.bz2", bz2("1 2 3\n4 5 6\n"));
  auto r = load_point_cloud(one);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->points.size(), 2u);
  const fs::path two = write("two.bz2", bz2("1 2 3\n") + bz2("4 5 6\n7 8 9\n"));
  r = load_point_cloud(two);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->points.size(), 3u);
  // Truncated stream: a clear error.
  const std::string whole = bz2(std::string(20000, '1') + " 2 3\n");
  const fs::path cut = write("cut.bz2", whole.substr(0, whole.size() / 2));
  r = load_point_cloud(cut);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("bzip2"), std::string::npos) << r.error().message;
  // Decompression bombs hit the limit.
  LoadLimits tight;
  tight.max_text_bytes = 1000;
  r = load_point_cloud(write("big.bz2", bz2(std::string(100000, ' '))), tight);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, core::ErrorCode::kLimitExceeded);
}

TEST_F(PointCloudIo, PcdRoundTripKeepsPointsAndSensorOrigin) {
  std::vector<core::Vec3f> pts;
  for (int i = 0; i < 1000; ++i) pts.emplace_back(0.01f * i, -0.02f * i, 1.5f);
  const fs::path p = dir_ / "scan.pcd";
  ASSERT_TRUE(save_pcd(p, pts, core::Vec3(1.5, -2.0, 0.5)).ok());
  auto r = load_point_cloud(p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->points, pts);
  ASSERT_TRUE(r->sensor_origin.has_value());
  EXPECT_LT((*r->sensor_origin - core::Vec3(1.5, -2.0, 0.5)).norm(), 1e-6);
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
}

TEST_F(PointCloudIo, ScanPcdKeepsPerPointOriginsAndThePose) {
  std::vector<core::Vec3f> pts, origins;
  for (int i = 0; i < 500; ++i) {
    pts.emplace_back(0.1f * i, 2.0f, 1.0f);
    origins.emplace_back(0.001f * i, 0.0f, 0.7f);  // the sensor moved during the turn
  }
  const fs::path p = dir_ / "scan_000001.pcd";
  ASSERT_TRUE(save_scan_pcd(p, pts, origins, core::Vec3(0, 0, 0.7), 0.5).ok());
  auto r = load_point_cloud(p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->points, pts);
  EXPECT_EQ(r->origins, origins);
  ASSERT_TRUE(r->sensor_origin.has_value());
  EXPECT_LT((*r->sensor_origin - core::Vec3(0, 0, 0.7)).norm(), 1e-6);
  EXPECT_NEAR(r->sensor_yaw_rad, 0.5, 1e-6);
  EXPECT_FALSE(save_scan_pcd(p, pts, {}, core::Vec3::Zero(), 0).ok());
  // An ordinary PCD has no origins.
  ASSERT_TRUE(save_pcd(dir_ / "plain.pcd", pts, core::Vec3(1, 2, 3)).ok());
  EXPECT_TRUE(load_point_cloud(dir_ / "plain.pcd")->origins.empty());
}

TEST_F(PointCloudIo, AsciiPcdWithExtraFieldsLoads) {
  const fs::path p = write("a.pcd",
                           "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\n"
                           "TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 9\n4 5 6 9\n");
  auto r = load_point_cloud(p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->points.size(), 2u);
  EXPECT_EQ(r->points[1], core::Vec3f(4, 5, 6));
  EXPECT_FALSE(r->sensor_origin.has_value());
}

TEST_F(PointCloudIo, PcdWithoutXyzIsRejected) {
  const fs::path p = write("n.pcd",
                           "VERSION 0.7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\n"
                           "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n");
  auto r = load_point_cloud(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("x, y and z"), std::string::npos) << r.error().message;
}

TEST_F(PointCloudIo, DamagedFilesGiveErrorsNotCrashes) {
  std::vector<core::Vec3f> pts;
  for (int i = 0; i < 200; ++i) pts.emplace_back(0.1f * i, 1.0f, -0.5f * i);
  const fs::path pcd = dir_ / "valid.pcd";
  ASSERT_TRUE(save_pcd(pcd, pts, core::Vec3(0, 0, 0)).ok());
  std::string ply_text =
      "ply\nformat ascii 1.0\nelement vertex 200\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (const auto& p : pts)
    ply_text += std::to_string(p.x()) + " 1 " + std::to_string(p.z()) + "\n";
  const fs::path mesh = dir_ / "valid_mesh.ply";
  ASSERT_TRUE(save_ply_mesh(mesh, {core::Vec3(0, 0, 0), core::Vec3(1, 0, 0), core::Vec3(0, 1, 0)},
                            {{0, 1, 2}})
                  .ok());
  const fs::path scan = dir_ / "valid_scan.pcd";
  ASSERT_TRUE(save_scan_pcd(scan, pts, pts, core::Vec3(0, 0, 1), 0.3).ok());
  const std::vector<std::pair<std::string, std::string>> originals = {
      {"pcd", read(pcd)}, {"pcd", read(scan)}, {"ply", ply_text}, {"ply", read(mesh)}};
  std::mt19937 rng(99);
  int loaded = 0, rejected = 0;
  for (const auto& [ext, bytes] : originals) {
    // Truncation at many lengths, then byte flips concentrated in the header.
    for (std::size_t len = 0; len < bytes.size(); len += 1 + bytes.size() / 60) {
      auto r = load_point_cloud(write("t." + ext, bytes.substr(0, len)));
      (r.ok() ? loaded : rejected) += 1;
    }
    for (int k = 0; k < 150; ++k) {
      std::string m = bytes;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int f = 0; f < flips; ++f) {
        const std::size_t at = rng() % std::min<std::size_t>(m.size(), 260);
        m[at] = static_cast<char>(rng() % 256);
      }
      auto r = load_point_cloud(write("f." + ext, m));
      (r.ok() ? loaded : rejected) += 1;
      if (r.ok()) {
        EXPECT_LE(r->points.size(), 100000u);
      }
    }
  }
  EXPECT_GT(rejected, 100);  // damage is noticed
  EXPECT_GT(loaded + rejected, 500);
}

TEST_F(PointCloudIo, AtomicWriteReplacesWholeFiles) {
  const fs::path p = dir_ / "out.json";
  ASSERT_TRUE(write_file_atomically(p, "first").ok());
  ASSERT_TRUE(write_file_atomically(p, "second").ok());
  EXPECT_EQ(read(p), "second");
  EXPECT_FALSE(write_file_atomically(dir_ / "missing" / "x", "y").ok());
}

TEST_F(PointCloudIo, FormatComesFromTheExtension) {
  EXPECT_EQ(format_from_path("a.PCD"), CloudFormat::kPcd);
  EXPECT_EQ(format_from_path("a.ply"), CloudFormat::kPly);
  EXPECT_EQ(format_from_path("a.dat.bz2"), CloudFormat::kTextBz2);
  EXPECT_EQ(format_from_path("a.xyz"), CloudFormat::kText);
  EXPECT_EQ(load_point_cloud(dir_ / "none.xyz").error().code, core::ErrorCode::kIo);
}

}  // namespace
}  // namespace sightline::io
