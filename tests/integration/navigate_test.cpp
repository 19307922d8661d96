// SPDX-License-Identifier: BSD-3-Clause
// `ignav navigate` run as a user runs it, without a browser: what it streams to 3D Slicer (read by
// the reference OpenIGTLink library), what it records, that a recording killed mid-session keeps
// its frames, and that a replay streams the session again and survives its end of stream.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlTransformMessage.h>
#include <nlohmann/json.hpp>

#include "ignav/streaming/igtl_server.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

const fs::path kLegoCt = fs::path(IGNAV_TEST_DATA_DIR) / "lego_phantom_ct";

/// An ignav process in the background, its stdout and stderr in files.
class Process {
 public:
  Process(const std::vector<std::string>& args, const fs::path& dir) : out_(dir / "stdout.txt"), err_(dir / "stderr.txt") {
    std::vector<std::string> all{IGNAV_CLI};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (posix_spawn(&pid_, IGNAV_CLI, &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Process() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  /// The JSON object the command prints first (--json), once it is whole.
  json info(std::chrono::milliseconds timeout = 60s) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      std::ifstream in(out_);
      const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (const auto close = text.find("\n}"); close != std::string::npos) return json::parse(text.substr(0, close + 2));
      std::this_thread::sleep_for(20ms);
    }
    return {};
  }
  int wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  void kill_now() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  [[nodiscard]] std::string stderr_text() const {
    std::ifstream in(err_);
    return {(std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()};
  }

 private:
  fs::path out_, err_;
  pid_t pid_ = -1;
};

class Navigate : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / fmt::format("ignav_nav_{}", ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "plan.mrk.json") << R"({"@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/markups-schema-v1.0.3.json#",
      "markups": [{"type": "Fiducial", "name": "Targets", "coordinateSystem": "LPS", "controlPoints": [
        {"label": "T-1", "position": [25, -20, -190], "positionStatus": "defined"},
        {"label": "T-2", "position": [-25, 20, -150], "positionStatus": "defined"}]}]})";
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::vector<std::string> navigate(std::vector<std::string> extra) const {
    std::vector<std::string> args{"navigate", "--ct", kLegoCt.string(), "--plan", (dir_ / "plan.mrk.json").string(), "--port", "0", "--json",
                                  "--web-dir", IGNAV_WEB_DIR, "--max-view-voxels", "4000000"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }
  fs::path dir_;
};

struct Received {
  std::string name;
  igtl::Matrix4x4 m;
  double timestamp = 0;
};

/// Reads TRANSFORM messages with the reference library for `duration`.
std::vector<Received> receive_with_reference_library(std::uint16_t port, std::chrono::milliseconds duration) {
  std::vector<Received> out;
  auto socket = igtl::ClientSocket::New();
  for (int attempt = 0; attempt < 200 && socket->ConnectToServer("127.0.0.1", port) != 0; ++attempt) std::this_thread::sleep_for(25ms);
  socket->SetReceiveTimeout(1000);
  const auto end = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < end) {
    auto header = igtl::MessageHeader::New();
    header->InitPack();
    if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) break;
    header->Unpack();
    auto t = igtl::TransformMessage::New();
    t->SetMessageHeader(header);
    t->AllocatePack();
    if (socket->Receive(t->GetPackBodyPointer(), t->GetPackBodySize()) != t->GetPackBodySize()) break;
    if (!(t->Unpack(1) & igtl::MessageHeader::UNPACK_BODY)) continue;
    Received r;
    r.name = header->GetDeviceName();
    t->GetMatrix(r.m);
    // The header's stamp is seconds and a 32-bit binary fraction of a second (not nanoseconds).
    unsigned int sec = 0, frac = 0;
    header->GetTimeStamp(&sec, &frac);
    r.timestamp = sec + frac / 4294967296.0;
    out.push_back(r);
  }
  socket->CloseSocket();
  return out;
}

/// StylusTipToReference must be StylusToReference with the simulated stylus's tip offset
/// (0, -160, 0) applied, rotation equal: checks every pair with the same stamp (either may have
/// been dropped on its own) and returns how many there were.
int tips_paired_with_offset(const std::vector<Received>& received) {
  std::map<double, const Received*> pose_at;
  for (const auto& r : received) {
    if (r.name == "StylusToReference") pose_at[r.timestamp] = &r;
  }
  int paired = 0;
  for (const auto& tip : received) {
    if (tip.name != "StylusTipToReference") continue;
    const auto it = pose_at.find(tip.timestamp);
    if (it == pose_at.end()) continue;
    ++paired;
    const auto& a = it->second->m;
    const auto& b = tip.m;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(b[r][3], a[r][3] - 160.0f * a[r][1], 0.02) << "at " << tip.timestamp << " s, row " << r;
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[r][c], a[r][c], 1e-6) << "at " << tip.timestamp << " s, rotation " << r << c;
    }
  }
  return paired;
}

TEST_F(Navigate, StreamsPlusNamedTransformsThatTheReferenceLibraryReads) {
  Process p(navigate({"--tracker", "sim", "--sim-rate-hz", "120", "--igtl-port", "0", "--igtl-version", "1", "--exit-after", "30"}), dir_);
  const json info = p.info();
  ASSERT_TRUE(info.contains("igtl_port")) << p.stderr_text();
  const auto received = receive_with_reference_library(info["igtl_port"].get<std::uint16_t>(), 3s);
  std::map<std::string, std::vector<const Received*>> by_name;
  for (const auto& r : received) by_name[r.name].push_back(&r);
  for (const char* name : {"StylusToReference", "StylusTipToReference", "StylusTipToRas", "ReferenceToTracker"})
    EXPECT_GT(by_name[name].size(), 100u) << name << " (" << received.size() << " messages in all)";
  // The tracker's rate, from the measurement stamps the messages carry: 120 Hz, not thinned. The
  // median step, so that messages a loaded machine's client was too slow for (its queue drops
  // them, by design) do not count as a slower tracker.
  const auto& poses = by_name["StylusToReference"];
  ASSERT_GT(poses.size(), 10u);
  std::vector<double> steps;
  for (std::size_t k = 1; k < poses.size(); ++k) steps.push_back(poses[k]->timestamp - poses[k - 1]->timestamp);
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  EXPECT_NEAR(1.0 / steps[steps.size() / 2], 120.0, 6.0);
  EXPECT_GT(tips_paired_with_offset(received), 100);
  p.kill_now();
}

TEST_F(Navigate, AKilledRecordingKeepsItsFramesAndReplaysThroughItsEnd) {
  const fs::path recording = dir_ / "session.igs.mha";
  {
    Process p(navigate({"--tracker", "sim", "--igtl-port", "-1", "--record", recording.string(), "--exit-after", "60"}), dir_);
    ASSERT_TRUE(p.info().contains("url")) << p.stderr_text();
    std::this_thread::sleep_for(2s);
    p.kill_now();  // no close(): the header's frame count was never written
  }
  Process info_run({"info", "--json", recording.string()}, dir_);
  ASSERT_EQ(info_run.wait(), 0) << info_run.stderr_text();
  const json rec = info_run.info();
  EXPECT_FALSE(rec["complete"].get<bool>());
  const auto frames = rec["frames"].get<int>();
  EXPECT_GT(frames, 100) << "about 2 s at 120 Hz were flushed frame by frame";
  std::map<std::string, int> ok;
  for (const auto& t : rec["transforms"]) ok[t["name"]] = t["frames_ok"];
  EXPECT_EQ(ok["StylusTipToStylus"], frames);
  EXPECT_EQ(ok["ReferenceToImage"], frames);
  EXPECT_EQ(ok["ReferenceToTracker"], frames);

  // The replay streams the recorded poses again, with the recorded tip, and keeps serving after
  // the recording ends (the page shows the tracker stopped; nothing crashes).
  Process replay(navigate({"--replay", recording.string(), "--igtl-port", "0", "--igtl-version", "1", "--exit-after", "5"}), dir_);
  const json started = replay.info();
  ASSERT_TRUE(started.contains("igtl_port")) << replay.stderr_text();
  EXPECT_NE(started["tracker"].get<std::string>().find("replay"), std::string::npos);
  const auto received = receive_with_reference_library(started["igtl_port"].get<std::uint16_t>(), 3500ms);
  int tips = 0;
  for (const auto& r : received) tips += r.name == "StylusTipToReference";
  EXPECT_GT(tips, frames / 2) << "most of the recording is streamed again";
  EXPECT_LE(tips, frames);
  EXPECT_EQ(replay.wait(), 0) << replay.stderr_text();
}

// Dropouts are part of the record: every frame is kept, the unseen tool marked MISSING in it, and
// a session that ends normally closes its file complete.
TEST_F(Navigate, RecordsDropoutsAsMissingFramesAndClosesTheFile) {
  const fs::path recording = dir_ / "dropouts.igs.mha";
  Process p(navigate({"--tracker", "sim", "--sim-dropout", "0.05", "--igtl-port", "-1", "--record", recording.string(), "--exit-after", "3"}), dir_);
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  const std::string said = p.stderr_text();  // before the next process (same folder) overwrites it
  Process info_run({"info", "--json", recording.string()}, dir_);
  ASSERT_EQ(info_run.wait(), 0) << info_run.stderr_text();
  const json rec = info_run.info();
  EXPECT_TRUE(rec["complete"].get<bool>());
  const int frames = rec["frames"].get<int>();
  EXPECT_GT(frames, 200) << "about 3 s at 120 Hz";
  std::map<std::string, int> ok;
  for (const auto& t : rec["transforms"]) ok[t["name"]] = t["frames_ok"];
  EXPECT_LT(ok["StylusToTracker"], frames) << "some frames have the pointer missing";
  EXPECT_GT(ok["StylusToTracker"], frames / 2);
  EXPECT_LT(ok["ReferenceToTracker"], frames);
  EXPECT_NE(said.find(fmt::format("recorded {} frames", frames)), std::string::npos) << said;
}

// The demo on the simulated webcam, end to end: it calibrates the camera from checkerboard views,
// pivot-calibrates the printed-marker pointer, registers on the touched fiducials and checks the
// accuracy at a target, each against the simulation's truth; the recording holds what was learned.
TEST_F(Navigate, WebcamDemoCalibratesRegistersAndChecksItsAccuracy) {
  const fs::path recording = dir_ / "webcam.igs.mha";
  Process p({"navigate", "--demo", "--tracker", "camera:sim", "--demo-wait-s", "0", "--port", "0", "--json", "--web-dir", IGNAV_WEB_DIR, "--max-view-voxels", "4000000",
             "--igtl-port", "-1", "--record", recording.string(), "--exit-after", "60"},
            dir_);
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  const std::string said = p.stderr_text();
  // The number between `before` and `after` where they first enclose one (no <regex>: GCC 12's
  // header trips -Wmaybe-uninitialized in the sanitizer build).
  const auto number = [&](const std::string& before, const std::string& after) {
    for (auto at = said.find(before); at != std::string::npos; at = said.find(before, at + 1)) {
      const char* start = said.c_str() + at + before.size();
      char* end = nullptr;
      const double v = std::strtod(start, &end);
      if (end != start && said.compare(static_cast<std::size_t>(end - said.c_str()), after.size(), after) == 0) return v;
    }
    return 1e9;
  };
  // Sized from runs: camera RMS 0.05 px, fx within 0.1 %; pivot RMS 0.05 mm, tip 0.02 mm off
  // (the tracker's pose filter keeps the pivoting tip in its divot), 0.1 mm and 0.04 mm with every
  // frame delayed 0-300 ms at random (the pivot then ends on a late frame, which it must not take
  // in: it took 5.3 mm so); FRE 0.46 mm, true TRE up to 0.33 mm; the accuracy check 0.3 mm.
  // Three more runs here gave the same to the digits printed (fx error -0.02 %, the check 0.27-0.28
  // mm). Each bound is about twice the worst seen, the delayed frames included.
  EXPECT_LT(number("RMS ", " px"), 0.1) << said;
  EXPECT_LT(std::abs(number("fx error ", " %")), 0.25) << said;
  EXPECT_LT(number("pivot RMS ", " mm"), 0.2) << said;
  EXPECT_LT(number("true tip error ", " mm"), 0.1) << said;
  EXPECT_LT(number("FRE ", " mm"), 0.7) << said;
  EXPECT_LT(number("true TRE max ", " mm"), 0.6) << said;
  EXPECT_LT(number("accuracy check T-1 ", " mm"), 0.6) << said;
  Process info_run({"info", "--json", recording.string()}, dir_);
  ASSERT_EQ(info_run.wait(), 0) << info_run.stderr_text();
  const json rec = info_run.info();
  std::map<std::string, int> ok;
  for (const auto& t : rec["transforms"]) ok[t["name"]] = t["frames_ok"];
  // Every rendered frame is recorded, and the stylus is seen in nearly all of them. How many frames
  // a minute gives depends on the machine: the webcam's 30 Hz where the tracking keeps up, 497
  // frames (8.3 Hz) under AddressSanitizer with a second test beside it, every one with the stylus.
  // So the count's bound is a floor of 5 Hz, and the stylus is checked frame for frame.
  const int frames = rec["frames"].get<int>();
  EXPECT_GT(frames, 300) << rec.dump();
  EXPECT_GT(ok["StylusToReference"], 0.9 * frames) << "the stylus is seen in nearly every frame: " << rec.dump();
  EXPECT_GT(ok["StylusTipToStylus"], 0) << "the learned tip is recorded once known";
  EXPECT_GT(ok["ReferenceToImage"], 0) << "and the registration";
}

// One ignav streams its simulated tracker over OpenIGTLink; another navigates on that stream
// (--tracker igtl:HOST:PORT, as it would on PLUS) and records what it receives.
TEST_F(Navigate, NavigatesOnAnotherIgnavsOpenIgtLinkStream) {
  fs::create_directories(dir_ / "source");
  Process source(navigate({"--tracker", "sim", "--sim-rate-hz", "100", "--igtl-port", "0", "--exit-after", "20"}), dir_ / "source");
  const json info = source.info();
  ASSERT_TRUE(info.contains("igtl_port")) << source.stderr_text();
  const int port = info["igtl_port"].get<int>();
  std::ofstream(dir_ / "tip.txt") << "1 0 0 0\n0 1 0 -160\n0 0 1 0\n0 0 0 1\n";
  const fs::path recording = dir_ / "received.igs.mha";
  Process p(navigate({"--tracker", fmt::format("igtl:127.0.0.1:{}", port), "--tip", (dir_ / "tip.txt").string(), "--igtl-port", "0", "--igtl-version", "1", "--record",
                      recording.string(), "--exit-after", "5"}),
            dir_);
  // It streams on too: with the tip known and no registration, the tip relative to the reference
  // goes out (as PLUS streams it after a pivot calibration), the tip in image space does not.
  const json relay = p.info();
  ASSERT_TRUE(relay.contains("igtl_port")) << p.stderr_text();
  std::map<std::string, int> relayed;
  const auto relayed_messages = receive_with_reference_library(relay["igtl_port"].get<std::uint16_t>(), 1500ms);
  for (const auto& r : relayed_messages) ++relayed[r.name];
  EXPECT_GT(relayed["StylusTipToReference"], 20) << "the tip is on the wire once it is calibrated";
  EXPECT_GT(tips_paired_with_offset(relayed_messages), 20) << "with the tip given in --tip applied to the pose received";
  EXPECT_EQ(relayed["StylusTipToRas"], 0) << "image space waits for the registration";
  EXPECT_GT(relayed["StylusToReference"], 20);
  ASSERT_EQ(p.wait(), 0) << p.stderr_text();
  Process info_run({"info", "--json", recording.string()}, dir_);
  ASSERT_EQ(info_run.wait(), 0) << info_run.stderr_text();
  const json rec = info_run.info();
  std::map<std::string, int> ok;
  for (const auto& t : rec["transforms"]) ok[t["name"]] = t["frames_ok"];
  // About 5 s at the source's 100 Hz (less the connection's start), every pose as it came.
  EXPECT_GT(ok["StylusToReference"], 300) << rec.dump();
  EXPECT_LE(rec["frames"].get<int>(), 560) << rec.dump();
  EXPECT_GT(ok["StylusTipToStylus"], 300) << "the tip given was recorded with every frame";
}

TEST_F(Navigate, RefusesBadOptionsWithOneLine) {
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--tracker", "magic"}, {"--tracker", "igtl:nowhere"}, {"--igtl-version", "3"},
                                              {"--tracker", "camera"}, {"--replay", "/no/such/file.igs.mha"}}) {
    Process p(navigate(bad), dir_);
    EXPECT_EQ(p.wait(), 2) << bad[0] << " " << bad[1];
    EXPECT_NE(p.stderr_text().find("ignav navigate:"), std::string::npos) << p.stderr_text();
  }
}

}  // namespace

namespace {

/// A WebSocket client on a plain socket, as small as the protocol allows (RFC 6455): the
/// upgrade with a chosen Origin, masked text frames out, unmasked frames in.
class RawWebSocket {
 public:
  RawWebSocket(std::uint16_t port, const std::string& origin) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    timeval timeout{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) return;
    const std::string upgrade = fmt::format(
        "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
        "Sec-WebSocket-Version: 13\r\nOrigin: {}\r\n\r\n",
        port, origin);
    (void)::send(fd_, upgrade.data(), upgrade.size(), MSG_NOSIGNAL);
    std::string response;
    char c = 0;
    while (response.find("\r\n\r\n") == std::string::npos && ::recv(fd_, &c, 1, 0) == 1) response += c;
    status_ = response.size() > 12 ? std::atoi(response.c_str() + 9) : 0;
  }
  ~RawWebSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int status() const { return status_; }
  void send_text(const std::string& text) {
    std::string frame{static_cast<char>(0x81)};
    if (text.size() < 126) {
      frame += static_cast<char>(0x80 | text.size());
    } else {
      frame += static_cast<char>(0x80 | 126);
      frame += static_cast<char>(text.size() >> 8);
      frame += static_cast<char>(text.size() & 0xff);
    }
    const char mask[4] = {0x12, 0x34, 0x56, 0x78};
    frame.append(mask, 4);
    for (std::size_t i = 0; i < text.size(); ++i) frame += static_cast<char>(text[i] ^ mask[i % 4]);
    (void)::send(fd_, frame.data(), frame.size(), MSG_NOSIGNAL);
  }
  /// The next text message, or "" when the connection ends or 5 s pass.
  std::string read_text() {
    unsigned char head[2];
    if (!read_exactly(head, 2)) return {};
    std::uint64_t length = head[1] & 0x7f;
    if (length >= 126) {
      unsigned char ext[8];
      const std::size_t n = length == 126 ? 2 : 8;
      if (!read_exactly(ext, n)) return {};
      length = 0;
      for (std::size_t i = 0; i < n; ++i) length = (length << 8) | ext[i];
    }
    std::string payload(length, '\0');
    if (!read_exactly(payload.data(), length)) return {};
    return (head[0] & 0x0f) == 0x1 ? payload : read_text();
  }

 private:
  bool read_exactly(void* out, std::size_t n) {
    auto* p = static_cast<char*>(out);
    for (std::size_t got = 0; got < n;) {
      const ssize_t r = ::recv(fd_, p + got, n - got, 0);
      if (r <= 0) return false;
      got += static_cast<std::size_t>(r);
    }
    return true;
  }
  int fd_ = -1;
  int status_ = 0;
};

// The hostile-input sweep ended `ignav navigate` (SIGABRT) with one message, and any web page could
// drive it. Now each bad message is answered with an error and the session goes on; a foreign
// origin does not get a socket at all.
TEST_F(Navigate, ThePageSocketAnswersBadCommandsAndRefusesForeignOrigins) {
  Process p(navigate({"--tracker", "sim", "--igtl-port", "-1", "--exit-after", "20"}), dir_);
  const json info = p.info();
  ASSERT_TRUE(info.contains("port")) << p.stderr_text();
  const auto port = info["port"].get<std::uint16_t>();
  RawWebSocket page(port, fmt::format("http://127.0.0.1:{}", port));
  ASSERT_EQ(page.status(), 101) << p.stderr_text();
  const std::string bad[] = {R"({"command":5})", R"({"command":"sim.occlude","seconds":"x"})", R"({"command":"workflow","action":5})",
                             R"([)", R"({"command":"workflow","action":"pivot.finish","label":{"x":[1,2]}})"};
  for (const auto& message : bad) page.send_text(message);
  int errors = 0, states = 0;
  for (int k = 0; k < 400 && (errors < 5 || states < 3); ++k) {
    const std::string text = page.read_text();
    ASSERT_FALSE(text.empty()) << "the navigator stopped answering: " << p.stderr_text();
    const json m = json::parse(text);
    if (m.value("type", "") == "error") ++errors;
    if (m.value("type", "") == "state" && errors == 5) ++states;  // still streaming after the last of them
  }
  EXPECT_EQ(errors, 5) << p.stderr_text();
  EXPECT_GE(states, 3);
  EXPECT_NE(p.stderr_text().find("'seconds' must be a number from 0 to 60"), std::string::npos) << p.stderr_text();
  RawWebSocket foreign(port, "http://evil.example");
  EXPECT_EQ(foreign.status(), 403) << "a page from another site got the navigator's socket";
  EXPECT_EQ(p.wait(), 0) << "the session ran to its end: " << p.stderr_text();
}

}  // namespace
