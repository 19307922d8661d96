// SPDX-License-Identifier: BSD-3-Clause
// The ignav command line, run as a user runs it: exit codes, one JSON object, one error line.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ignav/io/carm_io.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/sim/simulated_needle_robot.hpp"
#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/robot_server.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `ignav <args>` through the shell, capturing stdout and stderr (written to `err_file` as
/// it comes, for a test that reads it while the command runs).
Outcome ignav(const std::string& args, fs::path err_file = {}) {
  if (err_file.empty()) err_file = fs::path(::testing::TempDir()) / fmt::format("ignav_stderr_{}", getpid());
  const std::string command = fmt::format("'{}' {} 2>'{}'", IGNAV_CLI, args, err_file.string());
  Outcome r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  for (std::size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) r.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) / fmt::format("ignav_cli_{}", info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string at(const std::string& name) const { return "'" + (dir_ / name).string() + "'"; }
  fs::path dir_;
};

const fs::path kLegoCt = fs::path(IGNAV_TEST_DATA_DIR) / "lego_phantom_ct";

TEST_F(Cli, InfoOnTheLegoCtPrintsItsGeometryAsOneJsonObject) {
  const Outcome r = ignav("info --json '" + kLegoCt.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);  // throws (fails the test) unless stdout is exactly one JSON value
  EXPECT_EQ(j["kind"], "volume");
  EXPECT_EQ(j["dimensions"], json({512, 512, 108}));
  EXPECT_NEAR(j["spacing_mm"][0].get<double>(), 0.390625, 1e-9);
  EXPECT_NEAR(j["spacing_mm"][2].get<double>(), 1.875, 1e-6);
  EXPECT_EQ(j["origin_lps_mm"], json({-100.0, -100.0, -287.625}));
  EXPECT_EQ(j["direction"], json({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(j["value_range"][0].get<double>(), -3024.0);
}

TEST_F(Cli, BadInputExitsTwoWithOneLine) {
  fs::create_directories(dir_ / "ten");
  for (const char* name : {"126", "130", "133", "135", "138", "141", "144", "149", "151", "155"}) {
    fs::copy_file(kLegoCt / (std::string(name) + ".dcm"), dir_ / "ten" / (std::string(name) + ".dcm"));
  }
  const Outcome uneven = ignav("info " + at("ten"));
  EXPECT_EQ(uneven.exit_code, 2);
  EXPECT_TRUE(uneven.out.empty());
  EXPECT_EQ(std::count(uneven.err.begin(), uneven.err.end(), '\n'), 1) << uneven.err;
  EXPECT_NE(uneven.err.find("uneven slice spacing"), std::string::npos) << uneven.err;

  const Outcome missing = ignav("info " + at("nothing.nrrd"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos);

  const Outcome usage = ignav("info --no-such-flag x");
  EXPECT_EQ(usage.exit_code, 2);
  EXPECT_EQ(std::count(usage.err.begin(), usage.err.end(), '\n'), 1) << usage.err;

  const Outcome bad_scan = ignav("sim phantom --scan sideways -o " + at("x.nrrd"));
  EXPECT_EQ(bad_scan.exit_code, 2);
  EXPECT_NE(bad_scan.err.find("sideways"), std::string::npos);
  const Outcome bad_spacing = ignav("sim phantom --spacing 1,x,1 -o " + at("x.nrrd"));
  EXPECT_EQ(bad_spacing.exit_code, 2);
}

TEST_F(Cli, HelpAtEveryLevel) {
  for (const char* args : {"--help", "info --help", "convert --help", "sim --help", "sim phantom --help", "sim tracker --help",
                           "sim camera --help", "calibrate --help", "calibrate camera --help", "track --help", "print marker --help"}) {
    const Outcome r = ignav(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << args;
  }
}

TEST_F(Cli, SimPhantomWritesCtAndTruthThatInfoReads) {
  const Outcome r = ignav("sim phantom --scan rice --spacing 2,2,2 --json -o " + at("rice.nrrd") + " --truth " + at("rice.json") +
                      " --fiducials " + at("rice.mrk.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json made = json::parse(r.out);
  EXPECT_EQ(made["dimensions"][0], 100);
  EXPECT_TRUE(r.err.empty()) << "no progress bar when stderr is not a terminal: " << r.err;

  std::ifstream truth_file(dir_ / "rice.json");
  const json truth = json::parse(truth_file);
  EXPECT_EQ(truth["coordinate_system"], "LPS");
  EXPECT_EQ(truth["fiducials"].size(), 5u);
  EXPECT_EQ(truth["targets"].size(), 6u);

  const Outcome info = ignav("info --json " + at("rice.nrrd"));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json v = json::parse(info.out);
  EXPECT_EQ(v["spacing_mm"], json({2.0, 2.0, 2.0}));
  EXPECT_EQ(v["scalar_type"], "int16");
  const Outcome points = ignav("info --json " + at("rice.mrk.json"));
  ASSERT_EQ(points.exit_code, 0) << points.err;
  EXPECT_EQ(json::parse(points.out)["count"], 11);
}

TEST_F(Cli, DetectsTheNeedleHoldersBeadsInItsSimulatedCt) {
  const Outcome made = ignav("sim needle-holder-ct --json -o " + at("holder.nrrd") + " --model " + at("beads.txt") + " --truth " + at("truth.json"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const Outcome r = ignav("detect fiducials --json --ct " + at("holder.nrrd") + " --model " + at("beads.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  for (const char* key : {"beads_lps_mm", "matched", "correspondence", "T_image_model", "rms_mm", "second_best", "seconds"})
    EXPECT_TRUE(d.contains(key)) << key;
  EXPECT_EQ(d["matched"], 19);
  EXPECT_LT(d["rms_mm"].get<double>(), 0.15);
  EXPECT_FALSE(d["ambiguous"].get<bool>());
  // Every model point's bead where the truth has it, and T_image_model putting the model there.
  std::ifstream truth_file(dir_ / "truth.json");
  const json truth = json::parse(truth_file);
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = d["T_image_model"][static_cast<std::size_t>(i)].get<double>();
  for (std::size_t j = 0; j < 19; ++j) {
    const int c = d["correspondence"][j].get<int>();
    ASSERT_GE(c, 0);
    const auto& b = d["beads_lps_mm"][static_cast<std::size_t>(c)];
    const auto& t = truth["beads_lps_mm"][j];
    EXPECT_LT(Eigen::Vector3d(b[0].get<double>() - t[0].get<double>(), b[1].get<double>() - t[1].get<double>(), b[2].get<double>() - t[2].get<double>()).norm(),
              0.15)
        << j;
  }
  Eigen::Matrix4d truth_T;
  for (int i = 0; i < 16; ++i) truth_T(i / 4, i % 4) = truth["T_lps_holder"][static_cast<std::size_t>(i)].get<double>();
  const Eigen::Vector3d tip(0, 0, -55);  // a needle tip 55 mm from the holder's centre
  EXPECT_LT(((T * tip.homogeneous()).head<3>() - (truth_T * tip.homogeneous()).head<3>()).norm(), 0.25);

  // A model of two points, and a CT with no metal: one line each, exit 2.
  std::ofstream(dir_ / "two.txt") << "0 0 0\n10 0 0\n";
  const Outcome two = ignav("detect fiducials --ct " + at("holder.nrrd") + " --model " + at("two.txt"));
  EXPECT_EQ(two.exit_code, 2);
  EXPECT_NE(two.err.find("at least 3"), std::string::npos) << two.err;
  const Outcome lego = ignav("detect fiducials --ct '" + kLegoCt.string() + "' --model " + at("beads.txt"));
  EXPECT_EQ(lego.exit_code, 2);
  EXPECT_NE(lego.err.find("no metal"), std::string::npos) << lego.err;
}

TEST_F(Cli, ServesTheSimulatedNeedleRobot) {
  const Outcome served = ignav("robot serve --sim --port 0 --exit-after 0.5 --json");
  ASSERT_EQ(served.exit_code, 0) << served.err;
  const json info = json::parse(served.out);
  EXPECT_GT(info["port"].get<int>(), 0);
  EXPECT_EQ(info["robot"], "simulated needle robot");
  const Outcome real = ignav("robot serve --port 0 --exit-after 0.5");
  EXPECT_EQ(real.exit_code, 2);
  EXPECT_NE(real.err.find("--sim"), std::string::npos) << real.err;
}

TEST_F(Cli, AlignsTheSimulatedRobotFromACtOfItsHolder) {
  ignav::sim::SimulatedNeedleRobotOptions fast;
  fast.max_speed_mm_s = 40;
  fast.max_accel_mm_s2 = 400;
  ignav::sim::SimulatedNeedleRobot robot(fast);
  ASSERT_TRUE(robot.connect() && robot.enable());
  ignav::streaming::igtl::RobotServerOptions o;
  o.server.port = 0;
  auto server = ignav::streaming::igtl::RobotServer::start(robot, o);
  ASSERT_TRUE(server);
  const std::string at_robot = fmt::format("127.0.0.1:{}", (*server)->port());
  const Outcome made = ignav("sim needle-holder-ct -q -o " + at("home.nrrd") + " --model " + at("beads.txt") + " --robot " + at_robot);
  ASSERT_EQ(made.exit_code, 0) << made.err;
  // A path 5 mm beside the holder's axis at home, in the image.
  ASSERT_TRUE(ignav::io::write_plan(dir_ / "plan.mrk.json", ignav::Plan{{}, {}, {{"Biopsy", {5, 2, 40}, {3, 8, -50}}}}));
  const Outcome r = ignav("robot align --json --ct " + at("home.nrrd") + " --model " + at("beads.txt") + " --plan " + at("plan.mrk.json") +
                          " --robot " + at_robot);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json a = json::parse(r.out);
  for (const char* key : {"trajectory", "detection", "T_image_robot", "commanded_joints_mm", "reached_joints_mm", "achieved", "seconds"})
    EXPECT_TRUE(a.contains(key)) << key;
  EXPECT_EQ(a["trajectory"]["label"], "Biopsy");
  EXPECT_LT(a["achieved"]["target_offset_mm"].get<double>(), 0.01);
  EXPECT_EQ(robot.status().state, ignav::robot::RobotState::enabled);
  EXPECT_NE(robot.status().joints, (ignav::robot::Joints{0, 0, 0, 0}));
  // The rescan at the pose reached: the holder there, its truth naming the joints.
  const Outcome again = ignav("sim needle-holder-ct --json -o " + at("moved.nrrd") + " --truth " + at("moved.json") + " --robot " + at_robot);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(json::parse(again.out)["joints_mm"], a["reached_joints_mm"]);

  const Outcome spelled = ignav("robot align --ct " + at("home.nrrd") + " --model " + at("beads.txt") + " --plan " + at("plan.mrk.json") +
                                " --robot localhost");
  EXPECT_EQ(spelled.exit_code, 2);
  EXPECT_NE(spelled.err.find("HOST:PORT"), std::string::npos) << spelled.err;
  const Outcome joints = ignav("sim needle-holder-ct -q -o " + at("x.nrrd") + " --joints 1,2,30,4");
  EXPECT_EQ(joints.exit_code, 2);
  EXPECT_NE(joints.err.find("x2"), std::string::npos) << joints.err;
}

TEST_F(Cli, TheRobotDemoRunsUnattended) {
  const Outcome r = ignav("robot demo --unattended --json --speed 40 --folder " + at("demo"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  EXPECT_EQ(d["detection"]["matched"], 19);
  EXPECT_EQ(d["rescan"]["matched"], 19);
  EXPECT_LT(d["rescan"]["achieved"]["target_offset_mm"].get<double>(), 0.25);
  EXPECT_LT(d["truth"]["target_offset_mm"].get<double>(), 0.25);
  EXPECT_LT(d["truth"]["angle_deg"].get<double>(), 0.3);
  for (const char* file : {"home.nrrd", "reached.nrrd", "beads.txt", "plan.mrk.json"}) EXPECT_TRUE(fs::exists(dir_ / "demo" / file)) << file;
  const Outcome page = ignav("robot page --ct " + at("demo/home.nrrd") + " --model " + at("missing.txt") + " --exit-after 0.1");
  EXPECT_EQ(page.exit_code, 2);
  EXPECT_NE(page.err.find("missing.txt"), std::string::npos) << page.err;
}

TEST_F(Cli, DrrWritesOneRadiographPerViewAndRefusesAViewThatMisses) {
  ignav::StandardViewGeometry g;
  g.size_px = {128, 96};
  g.pixel_mm = {2.4, 2.4};
  ASSERT_TRUE(ignav::io::write_carm_geometry(dir_ / "carm.json", {ignav::standard_view("AP", 0, g), ignav::standard_view("LAT", 90, g)}));
  std::ofstream(dir_ / "T.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 186\n0 0 0 1\n";  // the LEGO CT's centre at the isocentre
  const std::string lego = "'" + kLegoCt.string() + "'";
  const Outcome r = ignav("drr --json --ct " + lego + " --geometry " + at("carm.json") + " --pose " + at("T.txt") + " -o " + at("drr"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  ASSERT_EQ(d["views"].size(), 2u);
  for (const char* name : {"AP", "LAT"}) {
    auto image = ignav::io::read_radiograph(dir_ / "drr" / (std::string(name) + ".nrrd"));
    ASSERT_TRUE(image) << image.error().message;
    EXPECT_EQ(image->columns, 128);
    EXPECT_EQ(image->rows, 96);
    EXPECT_GT(*std::max_element(image->values.begin(), image->values.end()), 0.5f) << name << ": the phantom's plastic shows";
  }
  auto written = ignav::io::read_carm_geometry(dir_ / "drr" / "geometry.json");
  ASSERT_TRUE(written);
  EXPECT_EQ((*written)[1].image, "LAT.nrrd");

  std::ofstream(dir_ / "away.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 5000\n0 0 0 1\n";
  const Outcome missed = ignav("drr --ct " + lego + " --geometry " + at("carm.json") + " --pose " + at("away.txt") + " -o " + at("x"));
  EXPECT_EQ(missed.exit_code, 2);
  EXPECT_NE(missed.err.find("misses the CT"), std::string::npos) << missed.err;
  std::ofstream(dir_ / "skew.txt") << "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  EXPECT_EQ(ignav("drr --ct " + lego + " --geometry " + at("carm.json") + " --pose " + at("skew.txt") + " -o " + at("x")).exit_code, 2);
}

TEST_F(Cli, RegisterXrayFindsTheCtInItsOwnDrrs) {
  // Radiographs: DRRs of the LEGO CT at a known pose; the registration starts from the isocentre.
  ignav::StandardViewGeometry g;
  g.size_px = {96, 96};
  g.pixel_mm = {3.2, 3.2};
  auto ap = ignav::standard_view("AP", 0, g), lat = ignav::standard_view("LAT", 90, g);
  ap.image = "AP.nrrd";
  lat.image = "LAT.nrrd";
  ASSERT_TRUE(ignav::io::write_carm_geometry(dir_ / "carm.json", {ap, lat}));
  std::ofstream(dir_ / "T.txt") << "0.9986 -0.0523 0 3\n0.0523 0.9986 0 -4\n0 0 1 190\n0 0 0 1\n";  // 3 degrees about z, 5 mm off the isocentre
  const std::string lego = "'" + kLegoCt.string() + "'";
  ASSERT_EQ(ignav("drr -q --ct " + lego + " --geometry " + at("carm.json") + " --pose " + at("T.txt") + " -o " + at("xr")).exit_code, 0);
  const Outcome r = ignav("register xray --json --ct " + lego + " --geometry " + at("xr/geometry.json") + " --search-mm 10 --search-deg 5 -o " + at("out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  for (const char* key : {"T_carm_ct", "similarity", "overlays", "seconds", "isocentre_mm"}) EXPECT_TRUE(d.contains(key)) << key;
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = d["T_carm_ct"][static_cast<std::size_t>(i)].get<double>();
  EXPECT_LT((T.block<3, 1>(0, 3) - Eigen::Vector3d(3, -4, 190)).norm(), 1.0) << T;
  EXPECT_LT(std::abs(std::atan2(T(1, 0), T(0, 0)) - std::atan2(0.0523, 0.9986)), 0.01);
  EXPECT_EQ(d["overlays"].size(), 2u);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "AP_overlay.png"));
  // A geometry whose image is not the view's size, and a view naming no image.
  auto wrong = ap;
  wrong.size_px = {64, 64};
  ASSERT_TRUE(ignav::io::write_carm_geometry(dir_ / "xr" / "wrong.json", {wrong, lat}));
  const Outcome sizes = ignav("register xray --ct " + lego + " --geometry " + at("xr/wrong.json") + " -o " + at("out2"));
  EXPECT_EQ(sizes.exit_code, 2);
  EXPECT_NE(sizes.err.find("AP"), std::string::npos) << sizes.err;
}

TEST_F(Cli, SimSpineXrayThenRegisterThePatientAndTheGuide) {
  // The simulated C-arm's dataset, then the patient from the isocentre and the guide from the start
  // a robot would report (5 mm, 5 degrees off); T_ct_component against the truth.
  const Outcome sim = ignav("sim spine-xray -q --json -o " + at("sx") + " --vertebrae L3-L4 --spacing-mm 2 --size 128 --pixel-mm 2.4");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  for (const char* file : {"ct.nrrd", "plan.mrk.json", "drill_guide.stl", "geometry.json", "AP.nrrd", "LAT.nrrd", "OBL40.nrrd", "truth.json"})
    EXPECT_TRUE(fs::exists(dir_ / "sx" / file)) << file;
  const Outcome r = ignav("register xray --json --ct " + at("sx/ct.nrrd") + " --geometry " + at("sx/geometry.json") + " --search-mm 10 --search-deg 5" +
                          " --component " + at("sx/drill_guide.stl") + " --component-init " + at("sx/T_carm_component_start.txt") + " -o " + at("out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  for (const char* key : {"T_carm_ct", "T_carm_component", "T_ct_component", "component", "similarity", "overlays", "seconds"}) EXPECT_TRUE(d.contains(key)) << key;
  EXPECT_EQ(d["component"]["start"], "given");
  EXPECT_TRUE(fs::exists(dir_ / "out" / "T_ct_component.txt"));
  const auto matrix = [](const json& m) {
    Eigen::Matrix4d T;
    for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = m[static_cast<std::size_t>(i)].get<double>();
    return T;
  };
  std::ifstream truth_file(dir_ / "sx" / "truth.json");
  const json truth = json::parse(truth_file);
  const Eigen::Matrix4d found = matrix(d["T_ct_component"]), expected = matrix(truth["T_ct_component"]);
  // The guide's tip in the CT (the patient's error and the guide's together), 2 mm voxels and 1.4 mm pixels at the isocentre.
  EXPECT_LT((found.block<3, 1>(0, 3) - expected.block<3, 1>(0, 3)).norm(), 1.0) << found << "\n" << expected;
  const double axes = found.col(2).head<3>().dot(expected.col(2).head<3>());
  EXPECT_GT(axes, std::cos(1.0 * std::numbers::pi / 180));
  // An open mesh is refused, naming the edge.
  std::ofstream(dir_ / "open.obj") << "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\n";
  const Outcome open = ignav("register xray --ct " + at("sx/ct.nrrd") + " --geometry " + at("sx/geometry.json") + " --levels 4 --component " + at("open.obj") +
                             " --component-init " + at("sx/T_carm_component_start.txt") + " -o " + at("out2"));
  EXPECT_EQ(open.exit_code, 2) << open.err;
  EXPECT_NE(open.err.find("not closed"), std::string::npos) << open.err;
  EXPECT_EQ(ignav("sim spine-xray -o " + at("bad") + " --vertebrae L4-L2").exit_code, 2);
}

TEST_F(Cli, EvalXrayCaptureWritesItsTableAndPlot) {
  const Outcome r = ignav("eval xray-capture --json --trials 1 --offsets-mm 0,20 --plot " + at("capture.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  ASSERT_EQ(d["rows"].size(), 2u);
  EXPECT_EQ(d["rows"][0]["successes"], 1);  // from the truth itself
  EXPECT_LT(d["rows"][0]["mtre_mm"]["median"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(d["rows"][1]["offset_deg"].get<double>(), 10.0);
  EXPECT_TRUE(fs::exists(dir_ / "capture.png"));
  EXPECT_EQ(ignav("eval xray-capture --offsets-mm=-5").exit_code, 2);
}

TEST_F(Cli, EvalXrayRobotRunsTheChainOnOneTrajectory) {
  // The whole chain, small: 6 hand-eye stations of 3 views, one trajectory on 128^2 views of a 2.5 mm CT.
  const Outcome r = ignav("eval xray-robot --json --trajectories 'L3 left' --calibration-poses 6 --calibration-views 3 --ct-spacing-mm 2.5"
                          " --guidance-size 128 --tip-plot " + at("tip.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json d = json::parse(r.out);
  EXPECT_EQ(d["calibration"]["methods"].size(), 8u);
  ASSERT_EQ(d["trajectories"].size(), 1u);
  EXPECT_EQ(d["trajectories"][0]["label"], "L3 left");
  EXPECT_LT(d["trajectories"][0]["kc"]["tip_mm"].get<double>(), 3.0);
  EXPECT_LT(d["trajectories"][0]["kc"]["axis_deg"].get<double>(), 2.0);
  EXPECT_LT(d["trajectories"][0]["tracker"]["tip_mm"].get<double>(), 3.0);
  for (const char* key : {"summary", "targets", "study", "seconds"}) EXPECT_TRUE(d.contains(key)) << key;
  EXPECT_TRUE(fs::exists(dir_ / "tip.png"));
  const Outcome bad = ignav("eval xray-robot --trajectories 'L9 left'");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("T1 left"), std::string::npos) << bad.err;  // it names those there are
}

TEST_F(Cli, ConvertKeepsMeshesPointsAndVolumes) {
  const std::string kidney = "'" + (fs::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk").string() + "'";
  ASSERT_EQ(ignav("convert " + kidney + " " + at("kidney.stl")).exit_code, 0);
  const Outcome stl = ignav("info --json " + at("kidney.stl"));
  ASSERT_EQ(stl.exit_code, 0) << stl.err;
  EXPECT_EQ(json::parse(stl.out)["triangles"], 17794);
  EXPECT_NEAR(json::parse(stl.out)["area_mm2"].get<double>(), 19406.57, 0.05);

  ASSERT_EQ(ignav("convert " + kidney + " " + at("kidney.xyz")).exit_code, 0);
  const Outcome xyz = ignav("info --json " + at("kidney.xyz"));
  EXPECT_EQ(json::parse(xyz.out)["count"], 8905);

  ASSERT_EQ(ignav("convert --quiet '" + kLegoCt.string() + "' " + at("lego.nii.gz")).exit_code, 0);
  const Outcome nii = ignav("info --json " + at("lego.nii.gz"));
  ASSERT_EQ(nii.exit_code, 0) << nii.err;
  EXPECT_EQ(json::parse(nii.out)["origin_lps_mm"], json({-100.0, -100.0, -287.625}));

  const Outcome wrong = ignav("convert " + kidney + " " + at("kidney.nrrd"));
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("cannot convert"), std::string::npos) << wrong.err;
}

TEST_F(Cli, SimTrackerRecordsAPlusSequence) {
  const Outcome r = ignav("sim tracker --motion pivot --duration 5 --rate 40 --json -o " + at("pivot.igs.mha") + " --truth " +
                      at("pivot.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Outcome info = ignav("info --json " + at("pivot.igs.mha"));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_EQ(j["kind"], "recording");
  EXPECT_EQ(j["frames"], 201);  // t = 0 .. 5 s at 40 Hz
  EXPECT_NEAR(j["rate_hz"].get<double>(), 40.0, 1e-6);
  EXPECT_TRUE(j["complete"].get<bool>());
  EXPECT_EQ(j["transforms"][0]["name"], "ReferenceToTracker");
  EXPECT_EQ(j["transforms"][1]["name"], "StylusToTracker");
  ASSERT_EQ(ignav("convert " + at("pivot.igs.mha") + " " + at("pivot.seq.nrrd")).exit_code, 0);
  EXPECT_EQ(json::parse(ignav("info --json " + at("pivot.seq.nrrd")).out)["frames"], 201);
}

TEST_F(Cli, CalibratesTheSimulatedWebcamFromItsOwnImages) {
  const Outcome made = ignav("sim camera --board chessboard:9x6 --square-mm 25 --views 12 --seed 3 --json -o " + at("calib"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const json truth = json::parse(made.out);
  // An image without the board is listed as rejected with the reason, not silently dropped.
  std::ofstream(dir_ / "calib" / "view_99.png") << "not a png";
  const Outcome r = ignav("calibrate camera --images '" + (dir_ / "calib").string() +
                          "/*.png' --board chessboard:9x6 --square-mm 25 --json -o " + at("camera.yml"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json c = json::parse(r.out);
  EXPECT_EQ(c["views_used"].size(), 12u);
  ASSERT_EQ(c["views_rejected"].size(), 1u);
  EXPECT_NE(c["views_rejected"][0]["reason"].get<std::string>().find("not a readable image"), std::string::npos);
  EXPECT_EQ(c["image_size"], json({640, 480}));
  // Rendered with 2 grey levels of noise: corners to ~0.05 px, the camera to a fraction of a pixel.
  EXPECT_LT(c["rms_px"].get<double>(), 0.2);
  EXPECT_NEAR(c["fx"].get<double>(), truth["fx"].get<double>(), 0.005 * truth["fx"].get<double>());
  EXPECT_NEAR(c["fy"].get<double>(), truth["fy"].get<double>(), 0.005 * truth["fy"].get<double>());
  EXPECT_NEAR(c["cx"].get<double>(), truth["cx"].get<double>(), 3.0);
  EXPECT_NEAR(c["cy"].get<double>(), truth["cy"].get<double>(), 3.0);
  EXPECT_NEAR(c["distortion"][0].get<double>(), truth["distortion"][0].get<double>(), 0.02);
  const Outcome info = ignav("info --json " + at("camera.yml"));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NEAR(json::parse(info.out)["fx"].get<double>(), c["fx"].get<double>(), 1e-9);

  const Outcome none = ignav("calibrate camera --images '" + (dir_ / "nothing").string() + "/*.png' --board chessboard:9x6 --square-mm 25");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("matches no file"), std::string::npos);
  const Outcome bad_charuco = ignav("calibrate camera --images 'x' --board charuco:5x7 --square-mm 25");
  EXPECT_EQ(bad_charuco.exit_code, 2);
  EXPECT_NE(bad_charuco.err.find("charuco:SQUARESXxSQUARESY:MARKER_MM"), std::string::npos);
}

TEST_F(Cli, CalibratesFromChArUcoViews) {
  const Outcome made = ignav("sim camera --board charuco:7x5:22:DICT_4X4_50 --square-mm 30 --views 12 --seed 4 --json -o " + at("calib"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const json truth = json::parse(made.out);
  const Outcome r = ignav("calibrate camera --images '" + (dir_ / "calib").string() +
                          "/*.png' --board charuco:7x5:22:DICT_4X4_50 --square-mm 30 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json c = json::parse(r.out);
  EXPECT_EQ(c["views_used"].size(), 12u);
  EXPECT_LT(c["rms_px"].get<double>(), 0.2);
  // 24 corners per view (against 54 on the 9x6 checkerboard): focal length within 1 %.
  EXPECT_NEAR(c["fx"].get<double>(), truth["fx"].get<double>(), 0.01 * truth["fx"].get<double>());
  EXPECT_NEAR(c["fy"].get<double>(), truth["fy"].get<double>(), 0.01 * truth["fy"].get<double>());
  EXPECT_NEAR(c["cx"].get<double>(), truth["cx"].get<double>(), 4.0);
  EXPECT_NEAR(c["cy"].get<double>(), truth["cy"].get<double>(), 4.0);
  const Outcome big_marker = ignav("calibrate camera --images 'x' --board charuco:7x5:30 --square-mm 30");
  EXPECT_EQ(big_marker.exit_code, 2);
}

TEST_F(Cli, CalibratesFromCircleGridsSymmetricAndAsymmetric) {
  // The laser-triangulation study's board kind (a 7x7 grid) and OpenCV's asymmetric one, found in
  // natural order (view_2 before view_10 does not matter to the camera, but the listing is checked).
  for (const std::string board : {"circles:7x7", "acircles:4x11"}) {
    const std::string spacing = board == "circles:7x7" ? "20" : "12";
    const Outcome made = ignav("sim camera --board " + board + " --spacing-mm " + spacing + " --size 1280x720 --views 12 --seed 5 --json -o " + at(board.substr(0, 3)));
    ASSERT_EQ(made.exit_code, 0) << made.err;
    const json truth = json::parse(made.out);
    const Outcome r = ignav("calibrate camera --images '" + (dir_ / board.substr(0, 3)).string() + "/*.png' --board " + board + " --spacing-mm " + spacing + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json c = json::parse(r.out);
    EXPECT_GE(c["views_used"].size(), 9u) << board << " (a view whose edge circle is cut by the image is refused)";
    EXPECT_LT(c["rms_px"].get<double>(), 0.1) << board;
    EXPECT_NEAR(c["fx"].get<double>(), truth["fx"].get<double>(), 0.003 * truth["fx"].get<double>()) << board;
    EXPECT_NEAR(c["fy"].get<double>(), truth["fy"].get<double>(), 0.003 * truth["fy"].get<double>()) << board;
    EXPECT_NEAR(c["cx"].get<double>(), truth["cx"].get<double>(), 2.0) << board;
    EXPECT_NEAR(c["cy"].get<double>(), truth["cy"].get<double>(), 2.0) << board;
  }
  // The laser plane's command names what is missing.
  const Outcome no_laser = ignav("calibrate laser-plane --images '" + (dir_ / "cir").string() + "/*.png' --laser-images '" + (dir_ / "none").string() +
                                 "/*.png' --board circles:7x7 --spacing-mm 20");
  EXPECT_EQ(no_laser.exit_code, 2);
  EXPECT_NE(no_laser.err.find("--laser-images"), std::string::npos) << no_laser.err;
  const Outcome tiny = ignav("calibrate camera --images 'x' --board circles:2x2 --spacing-mm 10");
  EXPECT_EQ(tiny.exit_code, 2);
  EXPECT_NE(tiny.err.find("at least 3x3"), std::string::npos) << tiny.err;
}

TEST_F(Cli, CameraCheckPassesTheTrueCalibrationAndFailsAWrongOne) {
  ASSERT_EQ(ignav("sim camera --board check --views 6 --seed 2 -o " + at("check")).exit_code, 0);
  const std::string images = "'" + (dir_ / "check").string() + "/*.png'";
  const Outcome good = ignav("calibrate camera-check --intrinsics " + at("check/camera_true.yml") + " --images " + images + " --json");
  ASSERT_EQ(good.exit_code, 0) << good.err;
  const json g = json::parse(good.out);
  EXPECT_TRUE(g["pass"].get<bool>()) << g.dump();
  EXPECT_EQ(g["views_used"].size(), 6u);
  EXPECT_LT(g["median_distance_error_mm"].get<double>(), 0.5);
  // The same camera with its distortion forgotten: the check fails and says to recalibrate.
  const json truth = json::parse(ignav("info --json " + at("check/camera_true.yml")).out);
  const auto matrix = [](int rows, int cols, const json& data) { return json{{"rows", rows}, {"cols", cols}, {"data", data}}; };
  std::ofstream(dir_ / "wrong.json") << json{{"image_width", 640}, {"image_height", 480},
                                             {"camera_matrix", matrix(3, 3, {truth["fx"], 0, truth["cx"], 0, truth["fy"], truth["cy"], 0, 0, 1})},
                                             {"distortion_coefficients", matrix(1, 5, {0, 0, 0, 0, 0})}}.dump();
  const Outcome bad = ignav("calibrate camera-check --intrinsics " + at("wrong.json") + " --images " + images);
  ASSERT_EQ(bad.exit_code, 0) << bad.err;
  EXPECT_NE(bad.out.find("FAIL"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("recalibrate"), std::string::npos);
  EXPECT_EQ(ignav("print check-pattern -o " + at("check.png")).exit_code, 0);
  EXPECT_EQ(ignav("print charuco -o " + at("charuco.png")).exit_code, 0);
  EXPECT_EQ(ignav("calibrate camera --images " + images + " --board check --square-mm 1").exit_code, 2);
}

TEST_F(Cli, TracksTheSimulatedWebcamAndRecords) {
  std::ofstream(dir_ / "tools.json") << R"({"tools": [
    {"name": "Reference", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 60}]},
    {"name": "Stylus", "dictionary": "DICT_4X4_50", "markers": [{"id": 5, "size_mm": 40},
      {"id": 6, "size_mm": 40, "T_tool_marker": [1,0,0,60, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}]})";
  const Outcome r = ignav("track --camera sim --tools " + at("tools.json") + " --reference Reference --frames 20 --json-lines --record " +
                          at("session.igs.mha"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  int n = 0;
  for (std::string line; std::getline(lines, line); ++n) {
    const json frame = json::parse(line);
    ASSERT_TRUE(frame.contains("timestamp_s"));
    ASSERT_EQ(frame["tools"].size(), 1u);
    EXPECT_EQ(frame["tools"][0]["name"], "Stylus");
    EXPECT_EQ(frame["tools"][0]["status"], "OK");
    EXPECT_EQ(frame["tools"][0]["T"].size(), 16u);
    EXPECT_EQ(frame["tools"][0]["markers"], 2);
    EXPECT_LT(frame["tools"][0]["rms_px"].get<double>(), 0.5);
  }
  EXPECT_EQ(n, 20);
  const json rec = json::parse(ignav("info --json " + at("session.igs.mha")).out);
  EXPECT_EQ(rec["frames"], 20);
  EXPECT_EQ(rec["transforms"][0]["name"], "StylusToReference");
  EXPECT_EQ(rec["transforms"][0]["frames_ok"], 20);

  const Outcome missing = ignav("track --camera /dev/no-such-camera --intrinsics x.yml --tools " + at("tools.json"));
  EXPECT_EQ(missing.exit_code, 2);
  const Outcome no_intrinsics = ignav("track --camera 0 --tools " + at("tools.json"));
  EXPECT_EQ(no_intrinsics.exit_code, 2);
  EXPECT_NE(no_intrinsics.err.find("--intrinsics is required"), std::string::npos);
}

TEST_F(Cli, EvalNeedleRobotRegistersEveryScanAndTheMotion) {
  // One group on the default scene's grid (the study's 512x512x105 takes a minute).
  const Outcome r = ignav("eval needle-robot --groups 1 --size 192x192 --slices 72 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["scans"].size(), 4u);
  EXPECT_EQ(j["scans"][0]["position"], "home");
  EXPECT_FALSE(j["scans"][0].contains("motion"));
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& s = j["scans"][k];
    ASSERT_FALSE(s.contains("error")) << s.dump();
    EXPECT_EQ(s["matched"], 19) << k;
    EXPECT_EQ(s["correct"], 19) << k;
    EXPECT_LT(s["rms_mm"].get<double>(), 0.3);
    EXPECT_LT(s["tip_error_mm"].get<double>(), 0.25);
    if (k > 0) {
      EXPECT_GT(s["motion"]["commanded_mm"].get<double>(), 5.0);
      EXPECT_LT(s["motion"]["tip_error_mm"].get<double>(), 0.25) << k;
    }
  }
  EXPECT_EQ(j["summary"]["all_correct"], 4);
  const Outcome table = ignav("eval needle-robot --groups 1 --size 160x160 --slices 64");
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("P3"), std::string::npos);
  EXPECT_EQ(ignav("eval needle-robot --groups 0").exit_code, 2);
  EXPECT_EQ(ignav("eval needle-robot --size 5x5").exit_code, 2);
}

TEST_F(Cli, EvalTrackingAccuracyPrintsTheTableAndMeetsItsTarget) {
  const Outcome r = ignav("eval tracking-accuracy --frames 6 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["locations"].size(), 27u);
  EXPECT_EQ(j["locations"][0]["location"], "r1a@5");
  EXPECT_EQ(j["ignav"]["locations_measured"], 27);
  // Seeds 1-8 at 6 frames: median 0.24-0.41 mm (the target is 2 mm).
  EXPECT_LT(j["ignav"]["median_mm"].get<double>(), 0.8);
  EXPECT_TRUE(j["target_met"].get<bool>());
  const Outcome table = ignav("eval tracking-accuracy --frames 2");
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("r3  "), std::string::npos);
  EXPECT_NE(table.out.find("paper's method"), std::string::npos);
  EXPECT_EQ(ignav("eval tracking-accuracy --frames 0").exit_code, 2);
  EXPECT_EQ(ignav("eval tracking-accuracy --camera 0").exit_code, 2);  // live needs intrinsics
}

TEST_F(Cli, EvalTrackingRateWritesEveryTransformAtTheEnd) {
  const Outcome r = ignav("eval tracking-rate --frames 200 --json -o " + at("rate.igs.mha"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["frames"], 200);
  // The rate is the frames over the time they took, and the latency's order statistics are ordered
  // and positive: a rate or a percentile computed from the wrong numbers breaks one of these.
  const double seconds = j["seconds"].get<double>();
  ASSERT_GT(seconds, 0.0);
  EXPECT_NEAR(j["rate_hz"].get<double>(), 200 / seconds, 1e-6 * j["rate_hz"].get<double>());
  const json& lat = j["latency_ms"];
  EXPECT_GT(lat["median"].get<double>(), 0.0);
  EXPECT_LE(lat["median"].get<double>(), lat["p95"].get<double>());
  EXPECT_LE(lat["p95"].get<double>(), lat["p99"].get<double>());
  EXPECT_LE(lat["p99"].get<double>(), lat["max"].get<double>());
  EXPECT_LT(lat["max"].get<double>(), 1000 * seconds);  // no frame waits longer than the whole run
  EXPECT_GT(j["ok_fraction"].get<double>(), 0.95);
  const json rec = json::parse(ignav("info --json " + at("rate.igs.mha")).out);
  EXPECT_EQ(rec["frames"], 200);
  EXPECT_EQ(rec["transforms"][0]["name"], "StylusToReference");
  // The recording holds the moving stylus at the times it was tracked, within the run.
  auto sequence = ignav::io::read_sequence(dir_ / "rate.igs.mha");
  ASSERT_TRUE(sequence) << sequence.error().message;
  ASSERT_EQ(sequence->frames.size(), 200u);
  double travelled_mm = 0;
  for (std::size_t i = 1; i < sequence->frames.size(); ++i) {
    const auto& a = sequence->frames[i - 1];
    const auto& b = sequence->frames[i];
    EXPECT_GT(b.timestamp_s, a.timestamp_s) << "frame " << i;
    travelled_mm += (b.transforms.at("StylusToReference").T.block<3, 1>(0, 3) - a.transforms.at("StylusToReference").T.block<3, 1>(0, 3)).norm();
  }
  EXPECT_LE(sequence->frames.back().timestamp_s - sequence->frames.front().timestamp_s, seconds);
  EXPECT_GT(travelled_mm, 1.0);
  const Outcome filtered = ignav("eval tracking-rate --frames 50 --filter --json");
  ASSERT_EQ(filtered.exit_code, 0) << filtered.err;
  EXPECT_GT(json::parse(filtered.out)["filter_lag_ms_at_100_mm_s"].get<double>(), 0.0);
}

// OpenCV's own sample views (tests/data/opencv_chessboard_left, docs/calibration.md). OpenCV's
// sample refines corners in a 23 x 23 px window, wider than the squares of some views, and moves
// 15 corners on the board's outer columns by 0.8-6.4 px (left02, 07, 09, 13); its calibration
// then says fx 536.1 at an RMS of 0.41 px. ignav's window follows the squares: fx 533.09, RMS
// 0.177 px, and its stated sigma (0.58 px) matches the jackknife over views (0.60 px).
TEST_F(Cli, CalibratesOpenCvsSampleViewsWithTheirCornersInPlace) {
  const fs::path data = fs::path(IGNAV_TEST_DATA_SOURCE) / "opencv_chessboard_left";
  const Outcome r = ignav("calibrate camera --images '" + (data / "left*.jpg").string() + "' --board chessboard:9x6 --square-mm 25 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["views_used"].size(), 13u);
  EXPECT_LT(j["rms_px"].get<double>(), 0.25);
  for (const auto& v : j["views_used"]) EXPECT_LT(v["rms_px"].get<double>(), 0.3) << v["image"];
  // Within 2 sigma of 533.1 (536.1, what the displaced corners give, is 5 sigma away).
  const double fx = j["fx"].get<double>(), sigma = j["sigma_fx_fy_cx_cy_px"][0].get<double>();
  EXPECT_NEAR(fx, 533.1, 1.2);
  EXPECT_GT(sigma, 0.3);
  EXPECT_LT(sigma, 1.2);
  EXPECT_NEAR(j["fy"].get<double>(), 533.1, 1.2);
}

TEST_F(Cli, TracksRenderedFramesAgainstTheTruthWrittenBesideThem) {
  std::ofstream(dir_ / "tools.json") << R"({"tools": [
    {"name": "Stylus", "dictionary": "DICT_4X4_50", "markers": [{"id": 5, "size_mm": 40},
      {"id": 6, "size_mm": 40, "T_tool_marker": [1,0,0,60, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}]})";
  const Outcome made = ignav("sim camera --tools " + at("tools.json") + " --views 10 -o " + at("frames"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  std::ifstream in(dir_ / "frames" / "truth.json");
  const json truth = json::parse(in);
  ASSERT_EQ(truth["frames"].size(), 10u);
  EXPECT_EQ(truth["frames"][0]["tools"][0]["markers"][0]["corners_px"].size(), 4u);
  const Outcome r = ignav("track --camera '" + (dir_ / "frames").string() + "/*.png' --intrinsics " + at("frames/camera_true.yml") +
                          " --tools " + at("tools.json") + " --json-lines");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(r.out);
  std::size_t f = 0;
  for (std::string line; std::getline(lines, line); ++f) {
    const json frame = json::parse(line);
    ASSERT_LT(f, 10u);
    ASSERT_EQ(frame["tools"][0]["status"], "OK") << "frame " << f;
    const auto& T = frame["tools"][0]["T"];
    const auto& T_true = truth["frames"][f]["tools"][0]["T_camera_tool"];
    for (int i : {3, 7, 11}) EXPECT_NEAR(T[i].get<double>(), T_true[i].get<double>(), 3.0) << "frame " << f;  // mm
  }
  EXPECT_EQ(f, 10u);
  // Relative to a reference that is never in view, the stylus has no pose, and each line says why:
  // the reference's state, while the stylus itself was seen.
  std::ofstream(dir_ / "with_reference.json") << R"({"tools": [
    {"name": "Reference", "dictionary": "DICT_4X4_50", "markers": [{"id": 30, "size_mm": 60}]},
    {"name": "Stylus", "dictionary": "DICT_4X4_50", "markers": [{"id": 5, "size_mm": 40},
      {"id": 6, "size_mm": 40, "T_tool_marker": [1,0,0,60, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}]})";
  const Outcome rel = ignav("track --camera '" + (dir_ / "frames").string() + "/*.png' --intrinsics " + at("frames/camera_true.yml") +
                            " --tools " + at("with_reference.json") + " --reference Reference --json-lines");
  ASSERT_EQ(rel.exit_code, 0) << rel.err;
  std::istringstream rel_lines(rel.out);
  std::size_t explained = 0;
  for (std::string line; std::getline(rel_lines, line);) {
    const json frame = json::parse(line);
    if (!frame.contains("tools")) continue;  // the summary
    EXPECT_EQ(frame["reference"]["status"], "MISSING") << line;
    const json& stylus = frame["tools"][0];
    EXPECT_EQ(stylus["status"], "MISSING") << line;
    EXPECT_EQ(stylus["own_status"], "OK") << line;
    explained += stylus.value("reason", "") == "the reference Reference is MISSING";
  }
  EXPECT_EQ(explained, 10u) << rel.out;
}

TEST_F(Cli, PivotCalibratesTheSimulatedStylusThroughTheFrameGraph) {
  ASSERT_EQ(ignav("sim tracker --motion pivot --duration 15 --seed 3 -o " + at("pivot.igs.mha") + " --truth " + at("truth.json")).exit_code, 0);
  std::ifstream in(dir_ / "truth.json");
  const json truth = json::parse(in);
  // StylusToReference is not recorded: it follows from StylusToTracker and ReferenceToTracker.
  const Outcome r = ignav("calibrate pivot " + at("pivot.igs.mha") + " --transform StylusToReference --json -o " + at("tip.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["p_tool_tip_mm"][k].get<double>(), truth["p_stylus_tip_mm"][k].get<double>(), 0.5);
  EXPECT_GT(j["rotation_span_deg"].get<double>(), 20.0);
  EXPECT_GT(j["poses_used"].get<int>(), 500);
  EXPECT_LT(j["rms_mm"].get<double>(), 2.0);
  EXPECT_EQ(j["tip_transform"]["name"], "StylusTipToStylus");
  EXPECT_TRUE(fs::exists(dir_ / "tip.json"));
  for (const char* method : {"sphere", "ransac"}) {
    const Outcome m = ignav(std::string("calibrate pivot ") + at("pivot.igs.mha") + " --transform StylusToTracker --json --method " + method);
    ASSERT_EQ(m.exit_code, 0) << method << ": " << m.err;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(json::parse(m.out)["p_tool_tip_mm"][k].get<double>(), truth["p_stylus_tip_mm"][k].get<double>(), 1.0) << method;
  }
  // Two transforms recorded and none named: the error lists them.
  const Outcome which = ignav("calibrate pivot " + at("pivot.igs.mha"));
  EXPECT_EQ(which.exit_code, 2);
  EXPECT_NE(which.err.find("--transform"), std::string::npos);
  // A dwell has no rotation: refused with the degrees seen and needed.
  ASSERT_EQ(ignav("sim tracker --motion dwell --duration 5 -o " + at("dwell.igs.mha")).exit_code, 0);
  const Outcome still = ignav("calibrate pivot " + at("dwell.igs.mha") + " --transform StylusToTracker");
  EXPECT_EQ(still.exit_code, 2);
  EXPECT_NE(still.err.find("needs at least 20.0"), std::string::npos) << still.err;
  // 4x4 matrices as text: one pose is not enough.
  std::ofstream(dir_ / "one.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  EXPECT_EQ(ignav("calibrate pivot " + at("one.txt")).exit_code, 2);
}

TEST_F(Cli, RegistersPointsFromFilesAndFromADwellRecording) {
  // Fixed fiducials in "image space" are the dwell points moved by a known transform.
  ASSERT_EQ(ignav("sim tracker --motion dwell --duration 16 --seed 5 -o " + at("dwell.igs.mha") + " --truth " + at("truth.json")).exit_code, 0);
  std::ifstream in(dir_ / "truth.json");
  const json truth = json::parse(in);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(-30, 200, -800);
  std::ofstream fixed(dir_ / "fixed.txt"), moving(dir_ / "moving.txt");
  for (const auto& p : truth["dwell_points_tracker_mm"]) {
    const Eigen::Vector3d q(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
    const Eigen::Vector3d f = R * q + t;
    fixed << f.x() << " " << f.y() << " " << f.z() << "\n";
    moving << q.x() << " " << q.y() << " " << q.z() + 0.3 << "\n";  // digitized with a small error
  }
  fixed.close();
  moving.close();
  std::ofstream(dir_ / "targets.txt") << "0 0 -850\n100 100 -700\n";
  const Outcome files = ignav("register points --fixed " + at("fixed.txt") + " --moving " + at("moving.txt") + " --targets " +
                              at("targets.txt") + " --fle-mm 0.5 --json -o " + at("T.txt"));
  ASSERT_EQ(files.exit_code, 0) << files.err;
  const json a = json::parse(files.out);
  EXPECT_EQ(a["T_fixed_moving"].size(), 16u);
  EXPECT_EQ(a["residuals_mm"].size(), 4u);
  EXPECT_EQ(a["predicted_tre_mm"].size(), 2u);
  EXPECT_LT(a["fre_mm"].get<double>(), 0.1);  // a common offset is absorbed by the translation
  EXPECT_FALSE(a["warnings"].empty());         // at least the FRE/TRE caution
  EXPECT_TRUE(fs::exists(dir_ / "T.txt"));

  // The same fiducials digitized by holding the simulated pointer still on each.
  const auto& tip = truth["p_stylus_tip_mm"];
  std::ofstream(dir_ / "tip.txt") << fmt::format("1 0 0 {}\n0 1 0 {}\n0 0 1 {}\n0 0 0 1\n", tip[0].get<double>(), tip[1].get<double>(),
                                                 tip[2].get<double>());
  const Outcome rec = ignav("register points --fixed " + at("fixed.txt") + " --moving-recording " + at("dwell.igs.mha") +
                            " --transform StylusToTracker --tip " + at("tip.txt") + " --json");
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  const json b = json::parse(rec.out);
  EXPECT_EQ(b["dwells"].size(), 4u);
  EXPECT_LT(b["fre_mm"].get<double>(), 1.0);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(b["T_fixed_moving"][row * 4 + col].get<double>(), R(row, col), 0.01);
    EXPECT_NEAR(b["T_fixed_moving"][row * 4 + 3].get<double>(), t(row), 2.0);
  }
  // The whole workflow: pivot-calibrate the same pointer, then register with the tip it found.
  ASSERT_EQ(ignav("sim tracker --motion pivot --duration 10 -o " + at("pivot.igs.mha")).exit_code, 0);
  ASSERT_EQ(ignav("calibrate pivot " + at("pivot.igs.mha") + " --transform StylusToTracker -o " + at("tip.json")).exit_code, 0);
  const Outcome chained = ignav("register points --fixed " + at("fixed.txt") + " --moving-recording " + at("dwell.igs.mha") +
                                " --transform StylusToTracker --tip " + at("tip.json") + " --json");
  ASSERT_EQ(chained.exit_code, 0) << chained.err;
  EXPECT_LT(json::parse(chained.out)["fre_mm"].get<double>(), 1.0);
  // Fewer fiducials than dwells: refused with both counts.
  std::ofstream(dir_ / "three.txt") << "0 0 0\n10 0 0\n0 10 0\n";
  const Outcome mismatch = ignav("register points --fixed " + at("three.txt") + " --moving-recording " + at("dwell.igs.mha") +
                                 " --transform StylusToTracker --tip " + at("tip.txt"));
  EXPECT_EQ(mismatch.exit_code, 2);
  EXPECT_NE(mismatch.err.find("4 dwells"), std::string::npos) << mismatch.err;
  EXPECT_EQ(ignav("register points --fixed " + at("fixed.txt")).exit_code, 2);
}

TEST_F(Cli, RegistersATracedSurfaceAndMapsItsTre) {
  // A bumpy dome (an OBJ written here), traced over part of it and seen displaced by 3 deg, 4 mm.
  const auto height = [](double x, double y) { return 40 * std::exp(-(x * x + y * y) / 2500.0) + 3 * std::sin(x / 9) * std::cos(y / 11); };
  std::ofstream obj(dir_ / "dome.obj");
  const int n = 41;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) obj << "v " << (i - 20) * 3.0 << " " << (j - 20) * 3.0 << " " << height((i - 20) * 3.0, (j - 20) * 3.0) << "\n";
  }
  for (int i = 0; i + 1 < n; ++i) {
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j + 1, b = a + 1, c = a + n, d = c + 1;
      obj << "f " << a << " " << c << " " << b << "\nf " << b << " " << c << " " << d << "\n";
    }
  }
  obj.close();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(2.5, -2.0, 2.2);
  std::ofstream traced(dir_ / "traced.txt");
  for (double x = -40; x <= 10; x += 1.3) {
    for (double y = -30; y <= 30; y += 1.3) {
      const Eigen::Vector3d q = R.transpose() * (Eigen::Vector3d(x, y, height(x, y)) - t);  // the points, before T_model_points
      traced << q.x() << " " << q.y() << " " << q.z() << "\n";
    }
  }
  traced.close();
  // The tracing covers about a fifth of the dome: refused by the default 28 % gate, with the numbers.
  const Outcome gated = ignav("register surface --model " + at("dome.obj") + " --points " + at("traced.txt"));
  EXPECT_NE(gated.exit_code, 0);
  EXPECT_NE(gated.err.find("below the 28 % needed"), std::string::npos) << gated.err;
  const Outcome r = ignav("register surface --model " + at("dome.obj") + " --points " + at("traced.txt") + " --min-coverage 0.1 --json -o " +
                          at("T.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_GT(j["coverage"].get<double>(), 0.12);
  EXPECT_LT(j["coverage"].get<double>(), 0.28);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_LT(j["rms_mm"].get<double>(), 0.1);
  EXPECT_LT(j["points_used"].get<int>(), j["points_read"].get<int>());  // thinned to 2 mm
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(j["T_model_points"][row * 4 + col].get<double>(), R(row, col), 2e-3);
    EXPECT_NEAR(j["T_model_points"][row * 4 + 3].get<double>(), t(row), 0.2);
  }
  std::ofstream(dir_ / "T_true.txt") << fmt::format("{} {} {} {}\n{} {} {} {}\n{} {} {} {}\n0 0 0 1\n", R(0, 0), R(0, 1), R(0, 2), t(0),
                                                    R(1, 0), R(1, 1), R(1, 2), t(1), R(2, 0), R(2, 1), R(2, 2), t(2));
  const Outcome map = ignav("eval tre-map --model " + at("dome.obj") + " --estimated " + at("T.txt") + " --true " + at("T_true.txt") +
                            " --json -o " + at("map.vtk"));
  ASSERT_EQ(map.exit_code, 0) << map.err;
  const json m = json::parse(map.out);
  EXPECT_LT(m["rms_mm"].get<double>(), 0.5);
  EXPECT_GE(m["max_mm"].get<double>(), m["rms_mm"].get<double>());
  const json info = json::parse(ignav("info --json " + at("map.vtk")).out);
  EXPECT_NE(info.dump().find("TRE_mm"), std::string::npos);
  // Go-ICP: the same tracing turned by 150 degrees and moved 200 mm, found without an initial pose.
  const Eigen::Matrix3d R_far = Eigen::AngleAxisd(150.0 * M_PI / 180, Eigen::Vector3d(0.3, -1, 0.4).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_far(200, -50, 80);
  std::ofstream far(dir_ / "far.txt");
  for (double x = -40; x <= 10; x += 1.3) {
    for (double y = -30; y <= 30; y += 1.3) {
      const Eigen::Vector3d q = R_far.transpose() * (Eigen::Vector3d(x, y, height(x, y)) - t_far);
      far << q.x() << " " << q.y() << " " << q.z() << "\n";
    }
  }
  far.close();
  const Outcome go = ignav("register surface --model " + at("dome.obj") + " --points " + at("far.txt") + " --method goicp --min-coverage 0.1 --time-limit-s 3 --json");
  ASSERT_EQ(go.exit_code, 0) << go.err;
  const json g = json::parse(go.out);
  EXPECT_EQ(g["method"], "goicp");
  // Noise-free, the ICP starts from rotations all around fit it exactly, so the best error is
  // within the tolerance and the bounds meet at once (a stop that proves little; the library's
  // tests cover the search itself).
  EXPECT_TRUE(g["go_icp"]["optimal"].get<bool>());
  EXPECT_GT(g["go_icp"]["icp_runs"].get<int>(), 100);
  // The time limit is the command's: what reading and preparing the model took is said, and the
  // search had the rest; a search cut short says so.
  EXPECT_EQ(g["go_icp"]["time_limit_s"].get<double>(), 3.0);
  EXPECT_GE(g["go_icp"]["prepare_seconds"].get<double>(), 0.0);
  EXPECT_FALSE(g["go_icp"]["stopped_at_time_limit"].get<bool>());
  EXPECT_LE(g["go_icp"]["upper_bound_mm2"].get<double>(), g["go_icp"]["tolerance_mm2"].get<double>() * 50);
  EXPECT_LT(g["rms_mm"].get<double>(), 0.1);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(g["T_model_points"][row * 4 + col].get<double>(), R_far(row, col), 2e-3);
    EXPECT_NEAR(g["T_model_points"][row * 4 + 3].get<double>(), t_far(row), 0.3);
  }
  // The dome as a point cloud, as a scan gives it: 81 x 81 points 1.5 mm apart and no faces, in
  // Go-ICP's own text layout (a count line, then x y z) and as a PLY of vertices only. The bound
  // measures distances to the points, the output says so, and the far tracing is found again (to
  // about the cloud's spacing: the traced points lie between the model's).
  constexpr int kCloud = 81;
  {
    std::ofstream xyz(dir_ / "dome_cloud.txt");
    xyz << kCloud * kCloud << "\n";
    for (int i = 0; i < kCloud; ++i) {
      for (int k = 0; k < kCloud; ++k) xyz << (i - 40) * 1.5 << " " << (k - 40) * 1.5 << " " << height((i - 40) * 1.5, (k - 40) * 1.5) << "\n";
    }
  }
  ASSERT_EQ(ignav("convert " + at("dome_cloud.txt") + " " + at("dome_cloud.ply")).exit_code, 0) << "points to a PLY without faces";
  for (const char* cloud : {"dome_cloud.txt", "dome_cloud.ply"}) {
    const Outcome c = ignav("register surface --model " + at(cloud) + " --points " + at("far.txt") + " --method goicp --min-coverage 0.1 --time-limit-s 3 --json");
    ASSERT_EQ(c.exit_code, 0) << cloud << ": " << c.err;
    const json k = json::parse(c.out);
    EXPECT_EQ(k["model"]["kind"], "point_cloud") << cloud;
    EXPECT_EQ(k["model"]["points"], kCloud * kCloud) << cloud;
    EXPECT_EQ(k["model"]["triangles"], 0) << cloud;
    EXPECT_FALSE(k["model"]["normals"].get<bool>()) << cloud;
    EXPECT_EQ(k["model"]["distances_to"], "the points themselves") << cloud;
    // Its area reconstructed from the points: the dome's 120 x 120 mm and its bumps.
    EXPECT_GT(k["model_area_mm2"].get<double>(), 0.9 * 120 * 120) << cloud;
    EXPECT_LT(k["model_area_mm2"].get<double>(), 1.3 * 120 * 120) << cloud;
    EXPECT_GT(k["coverage"].get<double>(), 0.12) << cloud;
    // The error where it matters: each traced point mapped by the estimate against the truth.
    Eigen::Matrix4d T_est;
    for (int e = 0; e < 16; ++e) T_est(e / 4, e % 4) = k["T_model_points"][e].get<double>();
    double sq = 0;
    int count = 0;
    for (double x = -40; x <= 10; x += 1.3) {
      for (double y = -30; y <= 30; y += 1.3, ++count) {
        const Eigen::Vector3d truth(x, y, height(x, y));
        const Eigen::Vector3d q = R_far.transpose() * (truth - t_far);
        sq += ((T_est.topLeftCorner<3, 3>() * q + T_est.col(3).head<3>()) - truth).squaredNorm();
      }
    }
    std::printf("%s: TRE %.2f mm over the tracing, RMS %.2f mm, optimal %d\n", cloud, std::sqrt(sq / count), k["rms_mm"].get<double>(),
                k["go_icp"]["optimal"].get<bool>());
    // 1.61 mm here from the best found in 3 s, 1.37 mm in 5 s (the proof at the default tolerance
    // takes longer on points than on the mesh): distances to points 1.5 mm apart let the tracing
    // slide along the smooth dome for almost no cost, which a mesh's planes do not. A wrong basin
    // would be tens of mm off; the bound leaves room for a loaded machine's shorter search.
    EXPECT_LT(std::sqrt(sq / count), 3.0) << cloud;
    const Outcome human = ignav("register surface --model " + at(cloud) + " --points " + at("traced.txt") + " --initial " + at("T.txt") +
                                " --min-coverage 0.1");
    ASSERT_EQ(human.exit_code, 0) << human.err;
    EXPECT_NE(human.out.find("model: a point cloud of 6561 points; distances (Go-ICP's bound, ICP's pairs) are to the points themselves"),
              std::string::npos) << human.out;
    EXPECT_NE(human.out.find("ICP ran point to point"), std::string::npos) << human.out;
  }
  EXPECT_EQ(ignav("register surface --model " + at("dome.obj") + " --points " + at("traced.txt") + " --method magic").exit_code, 2);
  EXPECT_EQ(ignav("register surface --model " + at("dome.obj") + " --points " + at("traced.txt") + " --method goicp --initial " + at("T.txt")).exit_code,
            2);
  EXPECT_EQ(ignav("eval tre-map --model " + at("dome.obj") + " --estimated " + at("T.txt") + " --true " + at("T_true.txt") + " -o " +
                  at("map.stl")).exit_code, 2);
}

// OpenCV's regression case 24871 (tests/data/handeye/, commented pose files in mm) through the
// command: every solver gives X = (permutation, (100, 200, 300) mm).
TEST_F(Cli, HandEyeOnOpenCvsRegressionCase) {
  const fs::path data = fs::path(IGNAV_TEST_DATA_SOURCE) / "handeye";
  const Outcome r = ignav("calibrate handeye --hand '" + (data / "opencv_24871_base_gripper.txt").string() + "' --eye '" +
                          (data / "opencv_24871_camera_target.txt").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["solvers"].size(), 8u);
  const double X[12] = {0, 0, -1, 100, 1, 0, 0, 200, 0, -1, 0, 300};
  for (const auto& solver : j["solvers"]) {
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(solver["X"][k].get<double>(), X[k], 1e-9) << solver["method"] << " entry " << k;
  }
}

TEST_F(Cli, HandEyeComparesEverySolver) {
  const auto pose = [](const Eigen::Vector3d& w, const Eigen::Vector3d& t) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.block<3, 3>(0, 0) = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    T.block<3, 1>(0, 3) = t;
    return T;
  };
  const Eigen::Matrix4d X = pose(Eigen::Vector3d(0.2, -1.0, 0.5), Eigen::Vector3d(30, -10, 80));
  const Eigen::Matrix4d base_target = pose(Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(500, 0, 0));
  std::ofstream robot(dir_ / "robot.txt"), camera(dir_ / "camera.txt");
  for (int i = 0; i < 8; ++i) {
    const Eigen::Matrix4d G = pose(Eigen::Vector3d(0.3 * std::sin(i), 0.4 * std::cos(1.3 * i), 0.2 + 0.25 * i), Eigen::Vector3d(300 + 10 * i, 20 * i, 200));
    const Eigen::Matrix4d C = X.inverse() * G.inverse() * base_target;
    robot << G.format(Eigen::IOFormat(Eigen::FullPrecision)) << "\n";
    camera << C.format(Eigen::IOFormat(Eigen::FullPrecision)) << "\n";
  }
  robot.close();
  camera.close();
  const Outcome r = ignav("calibrate handeye --hand " + at("robot.txt") + " --eye " + at("camera.txt") + " --leave-one-out --json -o " + at("X.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["solvers"].size(), 8u);
  for (const auto& solver : j["solvers"]) {
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(solver["X"][k].get<double>(), X(k / 4, k % 4), 1e-6) << solver["method"];
    EXPECT_LT(solver["rotation_residual_rad"].get<double>(), 1e-8);
    EXPECT_LT(solver["translation_residual_mm"].get<double>(), 1e-6);
    EXPECT_LT(solver["leave_one_out_mm"]["max"].get<double>(), 1e-6);
  }
  // The older spelling, one solver by its first author's name, and no leave-one-out unless asked.
  const Outcome one = ignav("calibrate hand-eye --robot " + at("robot.txt") + " --camera " + at("camera.txt") + " --method wang --json");
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const json jo = json::parse(one.out);
  ASSERT_EQ(jo["solvers"].size(), 1u);
  EXPECT_EQ(jo["solvers"][0]["method"], "wang");
  EXPECT_FALSE(jo["solvers"][0].contains("leave_one_out_mm"));
  for (int k = 0; k < 12; ++k) {
    EXPECT_NEAR(j["robot_world"]["T_gripper_camera"][k].get<double>(), X(k / 4, k % 4), 1e-6);
    EXPECT_NEAR(j["robot_world"]["T_base_target"][k].get<double>(), base_target(k / 4, k % 4), 1e-6);
  }
  EXPECT_TRUE(fs::exists(dir_ / "X.txt"));
  EXPECT_EQ(ignav("calibrate hand-eye --robot " + at("robot.txt") + " --camera " + at("camera.txt") + " --method magic").exit_code, 2);
}

TEST_F(Cli, StreamsTrackingOverOpenIgtLink) {
  std::ofstream(dir_ / "tools.json") << R"({"tools": [
    {"name": "Reference", "dictionary": "DICT_4X4_50", "markers": [{"id": 1, "size_mm": 60}]},
    {"name": "Stylus", "dictionary": "DICT_4X4_50", "markers": [{"id": 5, "size_mm": 40},
      {"id": 6, "size_mm": 40, "T_tool_marker": [1,0,0,60, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}]})";
  const fs::path err_file = dir_ / "track_stderr.txt";
  Outcome r;
  // Port 0: the server takes a free port and says which on stderr.
  std::thread run([&] {
    r = ignav(fmt::format("track --camera sim --tools {} --reference Reference --frames 90 --realtime --igtl-port 0 --record {}", at("tools.json"),
                          at("track.igs.mha")),
              err_file);
  });
  const std::string announced = "OpenIGTLink server on 127.0.0.1:";
  int port = 0;
  for (int attempt = 0; attempt < 1000 && port == 0; ++attempt) {
    std::ifstream in(err_file);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (const auto at_port = text.find(announced); at_port != std::string::npos && text.find('\n', at_port) != std::string::npos) {
      port = std::stoi(text.substr(at_port + announced.size()));
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::mutex mutex;
  std::vector<ignav::streaming::igtl::Message> received;
  std::atomic<bool> closed{false};
  std::unique_ptr<ignav::streaming::igtl::Client> client;
  for (int attempt = 0; port > 0 && attempt < 250 && !client; ++attempt) {
    auto c = ignav::streaming::igtl::Client::connect("127.0.0.1", static_cast<std::uint16_t>(port), [&](const ignav::streaming::igtl::ConnectionEvent& e) {
      std::lock_guard lock(mutex);
      if (e.kind == ignav::streaming::igtl::ConnectionEvent::Kind::message) received.push_back(e.message);
      if (e.kind == ignav::streaming::igtl::ConnectionEvent::Kind::closed) closed = true;
    }, std::chrono::milliseconds(200));
    if (c) {
      client = std::move(*c);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  run.join();
  ASSERT_GT(port, 0) << "no port announced: " << r.err;
  ASSERT_TRUE(client) << "could not connect to ignav track's server: " << r.err;
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (int k = 0; k < 100 && !closed; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto recorded = ignav::io::read_sequence(dir_ / "track.igs.mha");
  ASSERT_TRUE(recorded) << recorded.error().message;
  std::lock_guard lock(mutex);
  ASSERT_GE(received.size(), 10u) << r.err;
  // Each pose on the wire is one the tracker recorded (float32 on the wire): a matrix sent
  // transposed, inverted or relative to the wrong frame matches none of them.
  int matched = 0;
  for (const auto& m : received) {
    EXPECT_EQ(m.header.type, "TRANSFORM");
    EXPECT_EQ(m.header.device_name, "StylusToReference");
    ASSERT_EQ(m.metadata.size(), 1u);
    EXPECT_EQ(m.metadata[0].key, "TransformStatus");
    if (m.metadata[0].value != "OK") continue;
    auto T = ignav::streaming::igtl::decode_transform(m.content);
    ASSERT_TRUE(T) << T.error().message;
    double closest = 1e9;
    for (const auto& frame : recorded->frames) {
      const auto it = frame.transforms.find("StylusToReference");
      if (it != frame.transforms.end()) closest = std::min(closest, (it->second.T - *T).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(closest, 1e-3) << "a streamed pose the recording does not hold:\n" << *T;
    matched += closest < 1e-3;
  }
  EXPECT_GE(matched, 10);
  EXPECT_NE(r.err.find(announced + std::to_string(port)), std::string::npos) << r.err;
}

TEST_F(Cli, RunsTheRegistrationMonteCarlo) {
  const Outcome r = ignav("eval registration-mc --repetitions 200 --fle-mm 1.0 --json --plot " + at("mc.png") + " -o " + at("mc.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["rows"].size(), 16u);  // N = 5..20
  for (const auto& row : j["rows"]) {
    EXPECT_NEAR(row["fle_estimate_rms_mm"].get<double>(), 1.0, 0.1);
    EXPECT_NEAR(row["tre_rms_mm"].get<double>(), row["predicted_tre_rms_mm"].get<double>(), 0.12 * row["predicted_tre_rms_mm"].get<double>());
  }
  const cv::Mat plot = cv::imread((dir_ / "mc.png").string());
  EXPECT_EQ(plot.cols, 900);
  std::ifstream csv(dir_ / "mc.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("points,fre_rms_mm", 0), 0u);
  EXPECT_EQ(ignav("eval registration-mc --candidates 10").exit_code, 2);  // 20 drawn from 10
}

// --data: a data cloud registered as it lies, as Go-ICP's own demo does (model_bunny.txt against
// data_bunny.txt), here the kidney's vertices and half of them turned 115 degrees and moved, in
// Go-ICP's text layout, with the truth to judge the answer by.
TEST_F(Cli, BenchGoIcpRegistersAGivenDataCloudLikeGoIcpsDemo) {
  const std::string kidney = (fs::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk").string();
  ASSERT_EQ(ignav("convert '" + kidney + "' " + at("model.xyz")).exit_code, 0);
  const Outcome info = ignav("info --json '" + kidney + "'");
  const json bounds = json::parse(info.out)["bounds_mm"];
  const double split = bounds["min"][1].get<double>() + 0.55 * (bounds["max"][1].get<double>() - bounds["min"][1].get<double>());
  Eigen::Matrix4d T_data_model = Eigen::Matrix4d::Identity();
  T_data_model.topLeftCorner<3, 3>() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(0.4, -1.0, 0.7).normalized()).toRotationMatrix();
  T_data_model.topRightCorner<3, 1>() = Eigen::Vector3d(150, -80, 40);
  std::ifstream model(dir_ / "model.xyz");
  std::vector<Eigen::Vector3d> half;
  for (std::string line; std::getline(model, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    Eigen::Vector3d p;
    in >> p.x() >> p.y() >> p.z();
    if (p.y() < split) half.push_back((T_data_model * p.homogeneous()).head<3>());
  }
  {
    std::ofstream data(dir_ / "data.txt");
    data << half.size() << "\n";
    for (const auto& p : half) data << fmt::format("{} {} {}\n", p.x(), p.y(), p.z());
    std::ofstream truth(dir_ / "T_true.txt");
    truth << T_data_model.inverse().format(Eigen::IOFormat(Eigen::FullPrecision)) << "\n";
  }
  const Outcome r = ignav("bench goicp --model " + at("model.xyz") + " --data " + at("data.txt") + " --true " + at("T_true.txt") +
                         " --points 100 --trials 1 --tolerance-mm2 0.1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["model_kind"], "point_cloud");
  EXPECT_EQ(j["points"], 100);
  EXPECT_EQ(j["data_points_read"].get<std::size_t>(), half.size());
  EXPECT_LT(j["error_rms"].get<double>(), 1.0) << r.out;
  EXPECT_LT(j["rotation_error_rad"].get<double>(), 0.01);
  EXPECT_EQ(ignav("bench goicp --model " + at("model.xyz") + " --data " + at("nothing.txt")).exit_code, 2);
}

TEST_F(Cli, BenchGoIcpReportsEachTrialWithTheOptionsItRanWith) {
  // The paper's tolerance (0): each trial stops as soon as a pose fits that well, so this is quick.
  const std::string kidney = (fs::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk").string();
  const Outcome r = ignav("bench goicp --model '" + kidney + "' --trials 2 --tolerance-mm2 0 --outlier-fraction 0 --search-points 30 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["search_points"], 30);
  EXPECT_EQ(j["outlier_fraction"], 0.0);
  ASSERT_EQ(j["per_trial"].size(), 2u);
  for (const auto& t : j["per_trial"]) {
    EXPECT_TRUE(t["goicp_optimal"].get<bool>());
    EXPECT_LT(t["goicp_tre_mm"].get<double>(), 2.0);
    EXPECT_TRUE(t.contains("goicp_rotation_cubes") && t.contains("goicp_translation_cubes") && t.contains("goicp_unresolved_within_mm"));
  }
  EXPECT_EQ(j["goicp"]["success_rate"], 1.0);
  // 0.001 on points scaled into [-1, 1]^3, for a kidney about 106 mm long: about 2.8 mm^2 per point.
  EXPECT_NEAR(j["tolerance_mm2"].get<double>(), 2.8, 0.3);
  // Too few points for the bounds, or more than are traced: refused before the model is read.
  for (const char* n : {"3", "301"}) {
    const Outcome bad = ignav("bench goicp --model '" + kidney + "' --trials 1 --search-points " + n + " --json");
    EXPECT_EQ(bad.exit_code, 2);
    EXPECT_NE(bad.err.find(fmt::format("--search-points {}:", n)), std::string::npos) << bad.err;
  }
}

TEST_F(Cli, PrintsMarkersAndBoardsAtTheirPhysicalSize) {
  const Outcome r = ignav("print marker --dictionary DICT_4X4_50 --id 3 --size-mm 50 --dpi 300 --json -o " + at("m3.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat image = cv::imread((dir_ / "m3.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(image.empty());
  // The black square's width in pixels is 50 mm at 300 dpi: 590.6 px.
  const cv::Mat row = image.row(image.rows / 2);
  int first = -1, last = -1;
  for (int x = 0; x < row.cols; ++x) {
    if (row.at<std::uint8_t>(0, x) < 128) {
      if (first < 0) first = x;
      last = x;
    }
  }
  EXPECT_NEAR(last - first + 1, 50.0 / 25.4 * 300, 1.5);
  const Outcome board = ignav("print chessboard --cols 9 --rows 6 --square-mm 20 --json -o " + at("board.png"));
  ASSERT_EQ(board.exit_code, 0) << board.err;
  const json b = json::parse(board.out);
  EXPECT_LE(b["printed_mm"][0].get<double>(), 297.0);  // fits A4 landscape
  EXPECT_LE(b["printed_mm"][1].get<double>(), 210.0);
  EXPECT_EQ(ignav("print marker --id 99 -o " + at("x.png")).exit_code, 2);  // outside DICT_4X4_50
}

TEST_F(Cli, KillingARecorderLeavesAReadableRecording) {
  const fs::path rec = dir_ / "killed.igs.mha";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    execl(IGNAV_CLI, IGNAV_CLI, "sim", "tracker", "--realtime", "--duration", "600", "--rate", "100", "-o", rec.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait for well over 1 s of recording (about 700 bytes a frame), then kill -9.
  for (int i = 0; i < 500 && (!fs::exists(rec) || fs::file_size(rec) < 150'000); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const Outcome info = ignav("info --json '" + rec.string() + "'");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_GT(j["frames"].get<int>(), 100);  // > 1 s at 100 Hz
  EXPECT_EQ(j["transforms"][1]["frames_ok"], j["frames"]);
}

}  // namespace

namespace {

/// Exit 2 with one line on stderr that holds `says`.
void expect_refused(const Outcome& r, const std::string& says, const std::string& what) {
  EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": " << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << what << ": " << r.err;
}

// The hostile-input sweep's options that were ignored or misread: each is refused, naming itself.
TEST_F(Cli, OptionsOutOfRangeAreRefusedByName) {
  std::ofstream(dir_ / "poses.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  for (const char* span : {"0", "-5", "nan", "inf"})
    expect_refused(ignav(fmt::format("calibrate pivot {} --min-span-deg {}", at("poses.txt"), span)), "--min-span-deg", span);
  expect_refused(ignav("navigate --igtl-port -5 --ct " + at("none")), "--igtl-port", "igtl-port -5");
  expect_refused(ignav("track --camera sim --tools " + at("tools.json") + " --frames -1"), "--frames", "frames -1");
  expect_refused(ignav("register surface --model " + at("m.stl") + " --points " + at("p.txt") + " --time-limit-s nan"), "--time-limit-s", "nan");
  // A NaN never passes as a number, whatever the option: one with a range, and one without (HU).
  expect_refused(ignav("sim tracker --rate nan -o " + at("x.igs.mha")), "--rate: 'nan' is not a number from above 0 to 1000", "rate nan");
  expect_refused(ignav("navigate --surface-threshold nan --ct " + at("none")), "--surface-threshold: 'nan' is not a finite number", "HU nan");
  expect_refused(ignav("register surface --model " + at("m.stl") + " --points " + at("p.txt") + " --trim 0.1"), "--trim", "trim 0.1");
  expect_refused(ignav("sim camera --views 0 -o " + at("frames")), "--views", "views 0");
}

TEST_F(Cli, FilesThatAreNotWhatTheirNameSaysGetOneClearLine) {
  // A folder of 4x4 text transforms (under 128 bytes each) crashed the DICOM sniffing.
  fs::create_directories(dir_ / "poses");
  for (int k = 0; k < 3; ++k) std::ofstream(dir_ / "poses" / fmt::format("{}.txt", k)) << "1 0 0 " << k << "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  const Outcome folder = ignav("info --json " + at("poses"));
  EXPECT_EQ(folder.exit_code, 0) << folder.err;
  EXPECT_EQ(folder.err.find("internal error"), std::string::npos) << folder.err;
  fs::create_directories(dir_ / "junk");
  std::ofstream(dir_ / "junk" / "a") << "x";
  const Outcome junk = ignav("info " + at("junk"));
  EXPECT_EQ(junk.err.find("internal error"), std::string::npos) << junk.err;
  EXPECT_NE(junk.exit_code, 0);
  // A damaged DICOM slice: GDCM's hundreds of warning lines are not printed, ignav's one line is.
  fs::create_directories(dir_ / "damaged");
  {
    std::ifstream in(kLegoCt / "126.dcm", std::ios::binary);
    std::string slice((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t i = 300; i < 700; ++i) slice[i] = static_cast<char>(slice[i] ^ 0x55);
    std::ofstream(dir_ / "damaged" / "126.dcm", std::ios::binary) << slice;
  }
  expect_refused(ignav("info " + at("damaged")), "126.dcm", "damaged DICOM");
  // A tool file passed as transforms says what it expected and what it found.
  std::ofstream(dir_ / "t.json") << R"({"tools": []})";
  expect_refused(ignav("info " + at("t.json")), "found the keys 'tools'", "tools json");
  // A 3x4 matrix is a broken matrix, not broken points.
  std::ofstream(dir_ / "m.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 0\n";
  expect_refused(ignav("info " + at("m.txt")), "4x4", "three rows");
  // A truncated .nii.gz converts to nothing.
  const Outcome made = ignav("sim phantom --spacing 2,2,2 -o " + at("ct.nii.gz"));
  ASSERT_EQ(made.exit_code, 0) << made.err;
  std::string bytes;
  {
    std::ifstream in(dir_ / "ct.nii.gz", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ofstream(dir_ / "cut.nii.gz", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  expect_refused(ignav("convert " + at("cut.nii.gz") + " " + at("out.nrrd")), "truncated", "cut nii.gz");
  EXPECT_FALSE(fs::exists(dir_ / "out.nrrd"));
}

}  // namespace
