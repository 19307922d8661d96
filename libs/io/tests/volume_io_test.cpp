// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/volume_io.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

const std::filesystem::path kLegoCt = std::filesystem::path(IGNAV_TEST_DATA_DIR) / "lego_phantom_ct";

TEST(LegoPhantomCt, ReadsWithExactGeometry) {
  const auto v = read_volume(kLegoCt);
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_EQ(v->dimensions[0], 512u);
  EXPECT_EQ(v->dimensions[1], 512u);
  EXPECT_EQ(v->dimensions[2], 108u);
  EXPECT_NEAR(v->spacing_mm.x(), 0.390625, 1e-9);
  EXPECT_NEAR(v->spacing_mm.y(), 0.390625, 1e-9);
  EXPECT_NEAR(v->spacing_mm.z(), 1.875, 1e-6);
  EXPECT_NEAR(v->origin_lps_mm.x(), -100.0, 1e-6);
  EXPECT_NEAR(v->origin_lps_mm.y(), -100.0, 1e-6);
  EXPECT_NEAR(v->origin_lps_mm.z(), -287.625, 1e-6);
  EXPECT_LT((v->direction - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_EQ(v->stored_type, ScalarType::int16);
  // The last slice sits at z = -87.0 mm: T_lps_ijk maps voxel (0, 0, 107) there.
  const Eigen::Vector3d last = v->T_lps_ijk() * Eigen::Vector3d(0, 0, 107);
  EXPECT_NEAR(last.z(), -87.0, 1e-6);
  const auto [lo, hi] = std::minmax_element(v->voxels.begin(), v->voxels.end());
  EXPECT_EQ(*lo, -3024.0f);  // outside the field of view, after RescaleIntercept -1024
  EXPECT_GT(*hi, 200.0f);    // LEGO bricks are above +100 HU
}

TEST(LegoPhantomCt, NonContiguousTenSliceSubsetIsRefusedNamingTheGap) {
  testing::TempDir dir;
  for (const char* name : {"126", "130", "133", "135", "138", "141", "144", "149", "151", "155"}) {
    std::filesystem::copy_file(kLegoCt / (std::string(name) + ".dcm"), dir / (std::string(name) + ".dcm"));
  }
  const auto v = read_volume(dir.path());
  ASSERT_FALSE(v);
  EXPECT_EQ(v.error().code, Errc::invalid_argument);
  EXPECT_NE(v.error().message.find("uneven slice spacing"), std::string::npos) << v.error().message;
  // Groups at z -240.75..-233.25 and -143.25..-135.75: the gap is 90 mm, between -233.25 and -143.25.
  EXPECT_NE(v.error().message.find("90 mm"), std::string::npos) << v.error().message;
  EXPECT_NE(v.error().message.find("-233.25"), std::string::npos) << v.error().message;
  EXPECT_NE(v.error().message.find("-143.25"), std::string::npos) << v.error().message;
}

TEST(DicomSeries, DuplicateSliceIsRefused) {
  testing::TempDir dir;
  std::filesystem::copy_file(kLegoCt / "126.dcm", dir / "a.dcm");
  std::filesystem::copy_file(kLegoCt / "126.dcm", dir / "b.dcm");
  std::filesystem::copy_file(kLegoCt / "130.dcm", dir / "c.dcm");
  const auto v = read_volume(dir.path());
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find("duplicate slices"), std::string::npos) << v.error().message;
}

TEST(DicomSeries, TruncatedSliceIsRefused) {
  testing::TempDir dir;
  for (const char* name : {"4", "7", "10"}) {
    std::filesystem::copy_file(kLegoCt / (std::string(name) + ".dcm"), dir / (std::string(name) + ".dcm"));
  }
  ASSERT_TRUE(read_volume(dir.path())) << "three neighbouring slices read";
  testing::truncate_to(dir / "7.dcm", 0.6);
  const auto v = read_volume(dir.path());
  ASSERT_FALSE(v);
  EXPECT_EQ(v.error().code, Errc::io) << v.error().message;
}

TEST(DicomSeries, FolderWithoutDicomAndSingleFile) {
  testing::TempDir dir;
  testing::write_text(dir / "notes.txt", "not an image");
  EXPECT_EQ(read_volume(dir.path()).error().code, Errc::not_found);
  const auto single = read_volume(kLegoCt / "126.dcm");
  ASSERT_FALSE(single);
  EXPECT_NE(single.error().message.find("single DICOM file"), std::string::npos);
}

Volume oblique_volume(ScalarType type) {
  Volume v;
  v.dimensions = {7, 5, 4};
  v.spacing_mm = Eigen::Vector3d(0.5, 0.75, 2.0);
  v.origin_lps_mm = Eigen::Vector3d(-12.5, 30.25, -150.0);
  v.direction = so3_exp(Eigen::Vector3d(0.2, -0.35, 0.6));
  v.stored_type = type;
  v.voxels.resize(v.voxel_count());
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> d(-1000, 3000);
  for (auto& x : v.voxels) x = static_cast<float>(d(rng));
  if (type == ScalarType::float32) v.voxels[3] = 0.125f;
  return v;
}

class VolumeRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(VolumeRoundTrip, KeepsGeometryAndVoxels) {
  testing::TempDir dir;
  for (const ScalarType type : {ScalarType::int16, ScalarType::float32}) {
    const Volume v = oblique_volume(type);
    const auto path = dir / ("v" + GetParam());
    ASSERT_TRUE(write_volume(path, v));
    const auto back = read_volume(path);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->dimensions, v.dimensions);
    EXPECT_EQ(back->stored_type, type);
    EXPECT_LT((back->spacing_mm - v.spacing_mm).norm(), 1e-5);
    EXPECT_LT((back->origin_lps_mm - v.origin_lps_mm).norm(), 1e-4);
    EXPECT_LT((back->direction - v.direction).norm(), 1e-5);
    EXPECT_EQ(back->voxels, v.voxels);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, VolumeRoundTrip, ::testing::Values(".nrrd", ".nhdr", ".mha", ".mhd", ".nii", ".nii.gz"),
                         [](const auto& param_info) {
                           std::string n = param_info.param.substr(1);
                           std::replace(n.begin(), n.end(), '.', '_');
                           return n;
                         });

TEST(VolumeIo, RefusesTruncatedFiles) {
  testing::TempDir dir;
  for (const char* ext : {".nrrd", ".mha", ".nii"}) {
    const auto path = dir / (std::string("t") + ext);
    VolumeWriteOptions raw;
    raw.compress = false;
    ASSERT_TRUE(write_volume(path, oblique_volume(ScalarType::int16), raw));
    testing::truncate_to(path, 0.7);
    const auto v = read_volume(path);
    ASSERT_FALSE(v) << ext;
    EXPECT_EQ(v.error().code, Errc::io) << ext << ": " << v.error().message;
  }
}

TEST(VolumeIo, RefusesWrongMagicAndUnknownExtensions) {
  testing::TempDir dir;
  testing::write_text(dir / "junk.nrrd", "this is not a nrrd header\n");
  EXPECT_EQ(read_volume(dir / "junk.nrrd").error().code, Errc::io);
  testing::write_text(dir / "junk.nii", std::string(400, 'x'));
  EXPECT_FALSE(read_volume(dir / "junk.nii"));
  testing::write_text(dir / "image.png", "x");
  EXPECT_EQ(read_volume(dir / "image.png").error().code, Errc::invalid_argument);
  EXPECT_EQ(read_volume(dir / "missing.nrrd").error().code, Errc::not_found);
}

TEST(VolumeIo, RefusesNanVoxelsAndInconsistentSizes) {
  testing::TempDir dir;
  Volume v = oblique_volume(ScalarType::float32);
  v.voxels[10] = std::nanf("");
  const auto w = write_volume(dir / "nan.nrrd", v);
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("NaN"), std::string::npos);

  // A float file holding NaN (written by someone else) is refused on read.
  testing::write_text(dir / "nan.nhdr", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 1 1\nencoding: ascii\n\n1 nan\n");
  const auto r = read_volume(dir / "nan.nhdr");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("NaN or Inf"), std::string::npos) << r.error().message;

  Volume short_one = oblique_volume(ScalarType::int16);
  short_one.voxels.pop_back();
  EXPECT_EQ(write_volume(dir / "short.nrrd", short_one).error().code, Errc::invalid_argument);
  EXPECT_EQ(write_volume(dir / "v.png", oblique_volume(ScalarType::int16)).error().code, Errc::invalid_argument);
}


// The in-memory NIfTI that the viewer gets: ITK's reader must place it exactly where the volume is,
// for right- and left-handed grids, and the stored type must survive.
TEST(VolumeIo, EncodedNiftiReadsBackWithTheSameGeometry) {
  testing::TempDir dir;
  for (const ScalarType type : {ScalarType::int16, ScalarType::uint8, ScalarType::float32}) {
    for (const bool left_handed : {false, true}) {
      Volume v = oblique_volume(type);
      if (type == ScalarType::uint8)
        for (float& x : v.voxels) x = std::fabs(std::fmod(x, 200.0f));
      if (left_handed) v.direction.col(2) *= -1.0;
      const auto bytes = encode_nifti1(v);
      ASSERT_TRUE(bytes) << bytes.error().message;
      const auto path = dir / "encoded.nii";
      testing::write_text(path, *bytes);
      const auto back = read_volume(path);
      ASSERT_TRUE(back) << back.error().message;
      EXPECT_EQ(back->dimensions, v.dimensions);
      EXPECT_EQ(back->stored_type, type);
      EXPECT_LT((back->spacing_mm - v.spacing_mm).norm(), 1e-5);
      EXPECT_LT((back->origin_lps_mm - v.origin_lps_mm).norm(), 1e-4) << left_handed;
      EXPECT_LT((back->direction - v.direction).norm(), 1e-5) << left_handed << "\n" << back->direction;
      EXPECT_EQ(back->voxels, v.voxels);
    }
  }
}

TEST(VolumeIo, EncodingNiftiRefusesAnEmptyOrInconsistentVolume) {
  Volume empty;
  EXPECT_EQ(encode_nifti1(empty).error().code, Errc::invalid_argument);
  Volume v = oblique_volume(ScalarType::int16);
  v.voxels.pop_back();
  const auto bad = encode_nifti1(v);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("voxels for"), std::string::npos);
}
}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

/// A volume large enough that a cut or a flipped byte lands in its compressed data.
Volume textured_volume() {
  Volume v;
  v.dimensions = {48, 40, 12};
  v.spacing_mm = Eigen::Vector3d(0.8, 0.8, 1.5);
  v.origin_lps_mm = Eigen::Vector3d(-20, 10, -100);
  v.stored_type = ScalarType::int16;
  v.voxels.resize(v.voxel_count());
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> d(-1000, 2000);
  for (auto& x : v.voxels) x = static_cast<float>(d(rng));
  return v;
}

// The hostile-input sweep found a truncated .nii.gz converting with half its voxels wrong, and a
// truncated or garbled compressed .mha read with garbage: every compressed format is now inflated
// whole and its size checked against the header before ITK reads it.
TEST(VolumeIo, RefusesTruncatedOrGarbledCompressedFiles) {
  testing::TempDir dir;
  VolumeWriteOptions compressed;
  compressed.compress = true;
  for (const char* ext : {".nii.gz", ".mha", ".nrrd"}) {
    const auto path = dir / (std::string("c") + ext);
    ASSERT_TRUE(write_volume(path, textured_volume(), compressed)) << ext;
    ASSERT_TRUE(read_volume(path)) << ext;
    const std::string good = testing::read_text(path);
    for (const double fraction : {0.97, 0.7, 0.4}) {
      testing::write_text(path, good.substr(0, static_cast<std::size_t>(fraction * static_cast<double>(good.size()))));
      const auto v = read_volume(path);
      ASSERT_FALSE(v) << ext << " cut to " << fraction;
      EXPECT_EQ(v.error().code, Errc::io) << ext << ": " << v.error().message;
      EXPECT_EQ(v.error().message.find('\n'), std::string::npos) << "one line: " << v.error().message;
    }
    std::mt19937 rng(5);
    int refused = 0;
    for (int trial = 0; trial < 20; ++trial) {
      std::string garbled = good;
      const std::size_t from = good.size() / 2;
      for (int k = 0; k < 8; ++k) garbled[from + rng() % (good.size() - from - 8)] ^= static_cast<char>(1 + rng() % 255);
      testing::write_text(path, garbled);
      refused += read_volume(path) ? 0 : 1;
    }
    EXPECT_EQ(refused, 20) << ext << ": garbled compressed data read as valid";
  }
}

/// Writes float `value` over the 4 bytes at `offset` of a file.
void patch_float(const std::filesystem::path& path, std::size_t offset, float value) {
  std::string bytes = testing::read_text(path);
  std::memcpy(bytes.data() + offset, &value, 4);
  testing::write_text(path, bytes);
}

TEST(VolumeIo, RefusesANiftiWithoutAVoxelSizeOrMagic) {
  testing::TempDir dir;
  const auto path = dir / "p.nii";
  for (const float bad : {std::nanf(""), 0.0f, -1.0f, std::numeric_limits<float>::infinity()}) {
    ASSERT_TRUE(write_volume(path, oblique_volume(ScalarType::int16)));
    patch_float(path, 84, bad);  // pixdim[2]
    const auto v = read_volume(path);
    ASSERT_FALSE(v) << "pixdim[2] = " << bad << " read with spacing " << (v ? Eigen::RowVector3d(v->spacing_mm.transpose()) : Eigen::RowVector3d::Zero());
    EXPECT_NE(v.error().message.find("pixdim[2]"), std::string::npos) << v.error().message;
  }
  ASSERT_TRUE(write_volume(path, oblique_volume(ScalarType::int16)));
  std::string bytes = testing::read_text(path);
  bytes.replace(344, 4, std::string("n+x\0", 4));
  testing::write_text(path, bytes);
  const auto analyze = read_volume(path);
  ASSERT_FALSE(analyze) << "a corrupted magic was read (as Analyze 7.5, its origin lost)";
  EXPECT_NE(analyze.error().message.find("magic"), std::string::npos) << analyze.error().message;
}

/// While alive, files this process writes may not grow past `bytes` (ulimit -f); SIGXFSZ is
/// ignored, so a write past it fails with EFBIG instead of ending the process.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    ::getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit limited = previous_;
    limited.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &limited);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &previous_);
    std::signal(SIGXFSZ, previous_handler_);
  }

 private:
  rlimit previous_{};
  void (*previous_handler_)(int) = SIG_DFL;
};

// A write cut short (a full disk, ulimit -f) once left a partial .nii.gz or .mha at the path that
// then read back as valid. Writers now write beside the path and rename when whole.
TEST(VolumeIo, AWriteCutShortLeavesTheOldFileOrNone) {
  testing::TempDir dir;
  const Volume big = textured_volume();  // 46 kB of int16 voxels; about as much compressed (they are random)
  for (const char* ext : {".nii.gz", ".nii", ".mha", ".mhd", ".nrrd", ".nhdr"}) {
    const auto fresh = dir / (std::string("fresh") + ext);
    const auto kept = dir / (std::string("kept") + ext);
    ASSERT_TRUE(write_volume(kept, oblique_volume(ScalarType::int16))) << ext;
    const std::string before = testing::read_text(kept);
    {
      const FileSizeLimit limit(16 << 10);
      const auto a = write_volume(fresh, big);
      ASSERT_FALSE(a) << ext << ": a write past the file size limit reported success";
      EXPECT_EQ(a.error().code, Errc::io) << a.error().message;
      const auto b = write_volume(kept, big);
      ASSERT_FALSE(b) << ext;
    }
    EXPECT_FALSE(std::filesystem::exists(fresh)) << ext << ": a partial file was left at the path";
    EXPECT_EQ(testing::read_text(kept), before) << ext << ": the old file was changed";
    ASSERT_TRUE(read_volume(kept)) << ext;
  }
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    if (e.path().filename().string().starts_with(".")) left.push_back(e.path().filename().string());
  EXPECT_TRUE(left.empty()) << "temporary files left behind: " << ::testing::PrintToString(left);
}

}  // namespace
}  // namespace ignav::io
