// SPDX-License-Identifier: BSD-3-Clause
// Files listed as a person numbers them: natural order, a total one, from a glob or a folder.
#include "ignav/io/file_list.hpp"

#include <algorithm>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "temp_dir.hpp"

namespace ignav::io {
namespace {

TEST(NaturalOrder, NumbersCompareAsNumbers) {
  EXPECT_TRUE(natural_less("view2.png", "view10.png"));
  EXPECT_FALSE(natural_less("view10.png", "view2.png"));
  EXPECT_TRUE(natural_less("a9b", "a10a"));
  EXPECT_TRUE(natural_less("laser_on_2", "laser_on_10"));
  EXPECT_TRUE(natural_less("img", "img1"));
  EXPECT_TRUE(natural_less("x1y2", "x1y10"));
  EXPECT_FALSE(natural_less("same", "same"));
  // img1 and img01 are the same number: byte order breaks the tie, so neither is lost or doubled.
  EXPECT_NE(natural_less("img1", "img01"), natural_less("img01", "img1"));
  EXPECT_TRUE(natural_less("img99999999999999999999998", "img99999999999999999999999")) << "runs longer than any integer type";
}

TEST(NaturalOrder, IsAStrictWeakOrderOnShuffledNames) {
  std::vector<std::string> names;
  for (int i = 0; i < 40; ++i) names.push_back("scan_" + std::to_string(i) + (i % 3 ? ".png" : "_b.png"));
  names.push_back("scan_007.png");
  names.push_back("scan_7.png");
  std::mt19937 rng(3);
  for (int trial = 0; trial < 5; ++trial) {
    auto shuffled = names;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    std::sort(shuffled.begin(), shuffled.end(), [](const auto& a, const auto& b) { return natural_less(a, b); });
    for (std::size_t i = 1; i < shuffled.size(); ++i) EXPECT_FALSE(natural_less(shuffled[i], shuffled[i - 1])) << shuffled[i];
    EXPECT_EQ(shuffled.front(), "scan_0_b.png");
  }
}

TEST(ListFiles, GlobAndFolderInNaturalOrderAndNothingNamed) {
  testing::TempDir dir;
  for (const int i : {10, 2, 1}) std::ofstream(dir.path() / ("b" + std::to_string(i) + ".png")) << "x";
  std::ofstream(dir.path() / "notes.txt") << "x";
  auto globbed = list_files((dir.path() / "b*.png").string());
  ASSERT_TRUE(globbed) << globbed.error().message;
  ASSERT_EQ(globbed->size(), 3u);
  EXPECT_TRUE(globbed->at(0).ends_with("b1.png"));
  EXPECT_TRUE(globbed->at(1).ends_with("b2.png"));
  EXPECT_TRUE(globbed->at(2).ends_with("b10.png"));
  auto folder = list_files(dir.path().string());
  ASSERT_TRUE(folder);
  EXPECT_EQ(folder->size(), 4u);
  const auto none = list_files((dir.path() / "*.jpg").string(), "--laser-images");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::not_found);
  EXPECT_NE(none.error().message.find("--laser-images"), std::string::npos) << none.error().message;
}

}  // namespace
}  // namespace ignav::io
