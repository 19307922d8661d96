// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/point_set_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "temp_dir.hpp"

namespace ignav::io {
namespace {

std::vector<Markup> plan() {
  Markup fiducials{"Fiducial", "Fiducials", {}};
  fiducials.points.push_back(ControlPoint{"F-1", {12.5, -40.25, -250.0}, true, "stud top"});
  fiducials.points.push_back(ControlPoint{"F-2", {-30.0, 7.0, -248.125}, true, ""});
  fiducials.points.push_back(ControlPoint{"F-3", {0, 0, 0}, false, "not placed yet"});
  Markup trajectory{"Line", "Trajectory", {}};
  trajectory.points.push_back(ControlPoint{"entry", {1, 2, 3}, true, ""});
  trajectory.points.push_back(ControlPoint{"target", {4, 5, -6}, true, ""});
  return {fiducials, trajectory};
}

TEST(Markups, MrkJsonRoundTripsInBothCoordinateSystems) {
  testing::TempDir dir;
  for (const PatientFrame frame : {PatientFrame::lps, PatientFrame::ras}) {
    const auto path = dir / "plan.mrk.json";
    ASSERT_TRUE(write_markups(path, plan(), MarkupsWriteOptions{frame}));
    const auto doc = nlohmann::json::parse(testing::read_text(path));
    EXPECT_EQ(doc["markups"][0]["coordinateSystem"], frame == PatientFrame::lps ? "LPS" : "RAS");
    // In RAS the file holds (-x, -y, z) of the LPS point.
    const double x_in_file = doc["markups"][0]["controlPoints"][0]["position"][0].get<double>();
    EXPECT_DOUBLE_EQ(x_in_file, frame == PatientFrame::lps ? 12.5 : -12.5);

    const auto back = read_markups(path);
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_EQ(back->size(), 2u);
    EXPECT_EQ((*back)[1].type, "Line");
    EXPECT_EQ((*back)[1].name, "Trajectory");
    ASSERT_EQ((*back)[0].points.size(), 3u);
    EXPECT_EQ((*back)[0].points[0].label, "F-1");
    EXPECT_EQ((*back)[0].points[0].description, "stud top");
    EXPECT_EQ((*back)[0].points[0].p_lps_mm, Eigen::Vector3d(12.5, -40.25, -250.0));
    EXPECT_FALSE((*back)[0].points[2].defined);
  }
  const auto points = read_points(dir / "plan.mrk.json");
  ASSERT_TRUE(points);
  EXPECT_EQ(points->size(), 4u);  // the undefined point is left out
}

TEST(Markups, ReadsASlicerRasFile) {
  testing::TempDir dir;
  testing::write_text(dir / "slicer.mrk.json", R"({
    "@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/markups-schema-v1.0.0.json#",
    "markups": [{"type": "Fiducial", "coordinateSystem": "RAS", "coordinateUnits": "mm",
      "controlPoints": [{"id": "1", "label": "A", "position": [10.0, 20.0, 30.0], "positionStatus": "defined"}]}]})");
  const auto points = read_points(dir / "slicer.mrk.json");
  ASSERT_TRUE(points) << points.error().message;
  ASSERT_EQ(points->size(), 1u);
  EXPECT_EQ(points->front(), Eigen::Vector3d(-10, -20, 30));
}

TEST(Markups, FcsvIsRasAndRoundTrips) {
  testing::TempDir dir;
  ASSERT_TRUE(write_markups(dir / "f.fcsv", plan()));
  const std::string text = testing::read_text(dir / "f.fcsv");
  EXPECT_NE(text.find("CoordinateSystem = RAS"), std::string::npos);
  EXPECT_NE(text.find(",-12.5,40.25,-250,"), std::string::npos) << text;
  const auto back = read_markups(dir / "f.fcsv");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->front().points.size(), 4u);
  EXPECT_EQ(back->front().points[0].p_lps_mm, Eigen::Vector3d(12.5, -40.25, -250.0));
  EXPECT_EQ(back->front().points[0].label, "F-1");
  // A file that says LPS is taken as LPS.
  testing::write_text(dir / "lps.fcsv", "# CoordinateSystem = LPS\nid1,1,2,3,0,0,0,1,1,1,0,A,,\n");
  const auto lps = read_points(dir / "lps.fcsv");
  ASSERT_TRUE(lps);
  EXPECT_EQ(lps->front(), Eigen::Vector3d(1, 2, 3));
}

TEST(XyzText, AcceptsCommasCommentsAndACountLine) {
  const auto a = parse_xyz("# traced points\n3\n1 2 3\n4,5,6\n  7, 8 ,9  # last\n");
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->size(), 3u);
  EXPECT_EQ((*a)[1], Eigen::Vector3d(4, 5, 6));
  const auto b = parse_xyz("1.5 -2 3e2\n");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->front(), Eigen::Vector3d(1.5, -2, 300));
}

TEST(XyzText, RefusesBadRowsAndCountMismatch) {
  const auto count = parse_xyz("4\n1 2 3\n4 5 6\n");
  ASSERT_FALSE(count);
  EXPECT_NE(count.error().message.find("says 4 points but the file holds 2"), std::string::npos) << count.error().message;
  const auto row = parse_xyz("1 2 3\n4 5\n");
  ASSERT_FALSE(row);
  EXPECT_NE(row.error().message.find("line 2"), std::string::npos) << row.error().message;
  const auto nan = parse_xyz("1 2 nan\n");
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("'nan' is not a finite number"), std::string::npos) << nan.error().message;
}

TEST(Markups, RefusesCorruptFiles) {
  testing::TempDir dir;
  ASSERT_TRUE(write_markups(dir / "t.mrk.json", plan()));
  testing::truncate_to(dir / "t.mrk.json", 0.5);
  EXPECT_EQ(read_markups(dir / "t.mrk.json").error().code, Errc::io);
  testing::write_text(dir / "u.mrk.json", R"({"markups": [{"coordinateSystem": "XYZ"}]})");
  EXPECT_EQ(read_markups(dir / "u.mrk.json").error().code, Errc::invalid_argument);
  testing::write_text(dir / "p.mrk.json", R"({"markups": [{"controlPoints": [{"position": [1, "a", 3]}]}]})");
  EXPECT_EQ(read_markups(dir / "p.mrk.json").error().code, Errc::invalid_argument);
  testing::write_text(dir / "w.mrk.json", R"({"markups": [{"type": 5}]})");
  EXPECT_EQ(read_markups(dir / "w.mrk.json").error().code, Errc::invalid_argument);
  testing::write_text(dir / "n.mrk.json", R"({"points": []})");
  EXPECT_EQ(read_markups(dir / "n.mrk.json").error().code, Errc::invalid_argument);
  testing::write_text(dir / "bad.fcsv", "id,1,2\n");
  EXPECT_EQ(read_markups(dir / "bad.fcsv").error().code, Errc::invalid_argument);
  EXPECT_EQ(read_markups(dir / "points.vtp").error().code, Errc::invalid_argument);
  std::vector<Markup> nan = plan();
  nan[0].points[0].p_lps_mm.x() = std::nan("");
  EXPECT_EQ(write_markups(dir / "nan.mrk.json", nan).error().code, Errc::invalid_argument);
}

}  // namespace
}  // namespace ignav::io
