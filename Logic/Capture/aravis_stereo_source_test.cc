// Tests against real Aravis cameras: the library's in-process fake camera ("Fake_1") and a fake GigE
// Vision camera process (arv-fake-gv-camera-0.8 on 127.0.0.1) that the test starts and kills. The fake
// cameras draw a diagonal ramp, pixel (x, y) = (x + y + frame_id) mod 255 (Aravis's
// arv_fake_camera_diagonal_ramp at default gain/exposure), which is the independent truth for the
// pixel conversion.
#ifdef NIR_HAVE_ARAVIS

#include <arv.h>
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <optional>
#include <thread>

#include "Capture/aravis_camera.h"
#include "Capture/aravis_stereo_source.h"
#include "Capture/capture_options.h"

namespace nir {
namespace {

constexpr const char* kGvSerial = "NIRTESTL";

// This test process in a network namespace of its own (root only), with its own loopback: its fake
// camera's 127.0.0.1:3956 then collides with no other process's. Returns whether it is.
bool InOwnNetworkNamespace() {
  static const bool own = [] {
    if (geteuid() != 0 || unshare(CLONE_NEWNET) != 0) return false;
    return std::system("ip link set lo up") == 0;
  }();
  return own;
}

// The fake GigE camera as a child process; stopped (SIGKILL) on Kill() or destruction. Only one can
// listen on 127.0.0.1 (GVCP port 3956): each test process takes a network namespace of its own, or,
// without root, concurrent test processes (ctest -j) take turns through a lock file.
class FakeGvCamera {
 public:
  explicit FakeGvCamera(const std::string& serial) : serial_(serial) {
    if (!InOwnNetworkNamespace()) {
      // Close-on-exec: the camera process must not inherit (and outlive us holding) the lock.
      lock_fd_ = open("/tmp/nirtrack-arv-fake-gv-camera.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0666);
      if (lock_fd_ >= 0) flock(lock_fd_, LOCK_EX);
    }
    Start();
  }
  // (Re)starts the camera process: a camera plugged back in.
  void Start() {
    const std::string serial = serial_;
    ready_ = false;
    pid_ = fork();
    if (pid_ == 0) {
      execlp("arv-fake-gv-camera-0.8", "arv-fake-gv-camera-0.8", "-i", "127.0.0.1", "-s",
             serial.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until discovery sees it.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;  // exited: port 3956 busy or the tool is missing
      }
      for (const auto& camera : ListAravisCameras())
        if (camera.serial == serial) {
          ready_ = true;
          return;
        }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ~FakeGvCamera() {
    Kill();
    if (lock_fd_ >= 0) close(lock_fd_);  // releases the lock
  }
  bool ready() const { return ready_; }
  void Kill() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }

 private:
  std::string serial_;
  pid_t pid_ = -1;
  int lock_fd_ = -1;
  bool ready_ = false;
};

// Checks the fake camera's ramp: every pixel equals (x + y + offset) mod 255 for one offset.
void ExpectDiagonalRamp8(const cv::Mat& image) {
  ASSERT_EQ(image.type(), CV_8UC1);
  const int offset = image.at<std::uint8_t>(0, 0);
  int wrong = 0;
  for (int y = 0; y < image.rows; y += 7)
    for (int x = 0; x < image.cols; x += 5)
      wrong += image.at<std::uint8_t>(y, x) != (x + y + offset) % 255;
  EXPECT_EQ(wrong, 0);
}

TEST(MonoBufferToMat, ConvertsMono8RowMajor) {
  const std::vector<std::uint8_t> data{1, 2, 3, 4, 5, 6};
  const cv::Mat image = MonoBufferToMat(data.data(), data.size(), 3, 2, ARV_PIXEL_FORMAT_MONO_8);
  ASSERT_EQ(image.type(), CV_8UC1);
  ASSERT_EQ(image.cols, 3);
  ASSERT_EQ(image.rows, 2);
  EXPECT_EQ(image.at<std::uint8_t>(1, 0), 4);
  EXPECT_EQ(image.at<std::uint8_t>(0, 2), 3);
}

TEST(MonoBufferToMat, WidensMono12ToTheTopOf16Bits) {
  // Little-endian 12-bit values 0xABC and 0x001.
  const std::vector<std::uint8_t> data{0xBC, 0x0A, 0x01, 0x00};
  const cv::Mat image = MonoBufferToMat(data.data(), data.size(), 2, 1, ARV_PIXEL_FORMAT_MONO_12);
  ASSERT_EQ(image.type(), CV_16UC1);
  EXPECT_EQ(image.at<std::uint16_t>(0, 0), 0xABC0);
  EXPECT_EQ(image.at<std::uint16_t>(0, 1), 0x0010);
}

TEST(MonoBufferToMat, KeepsMono16) {
  const std::vector<std::uint8_t> data{0x34, 0x12, 0xFF, 0xFF};
  const cv::Mat image = MonoBufferToMat(data.data(), data.size(), 2, 1, ARV_PIXEL_FORMAT_MONO_16);
  EXPECT_EQ(image.at<std::uint16_t>(0, 0), 0x1234);
  EXPECT_EQ(image.at<std::uint16_t>(0, 1), 0xFFFF);
}

TEST(MonoBufferToMat, RejectsColourPackedAndShortBuffers) {
  const std::vector<std::uint8_t> data(12, 0);
  try {
    MonoBufferToMat(data.data(), data.size(), 2, 2, ARV_PIXEL_FORMAT_RGB_8_PACKED);
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("RGB8"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MonoBufferToMat(data.data(), data.size(), 2, 2, ARV_PIXEL_FORMAT_MONO_12_PACKED),
               SourceError);
  try {
    MonoBufferToMat(data.data(), data.size(), 4, 4, ARV_PIXEL_FORMAT_MONO_8);
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("4x4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("12 bytes"), std::string::npos) << e.what();
  }
}

TEST(AravisCamera, FakeInterfaceCameraDeliversTheRampInMono8) {
  AravisCameraOptions options;
  options.pixel_format = "Mono8";
  options.region = cv::Rect(0, 0, 320, 240);
  AravisCamera camera("Fake_1", options);
  EXPECT_EQ(camera.width(), 320);
  EXPECT_EQ(camera.height(), 240);
  EXPECT_EQ(camera.pixel_format(), "Mono8");
  camera.StartAcquisition();
  auto first = camera.Pop(2.0);
  auto second = camera.Pop(2.0);
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->image.size(), cv::Size(320, 240));
  ExpectDiagonalRamp8(first->image);
  EXPECT_EQ(first->image.at<std::uint8_t>(0, 0), first->frame_id % 255);
  EXPECT_GT(second->frame_id, first->frame_id);
  // 25 Hz free run: successive host timestamps a frame period apart.
  EXPECT_NEAR(second->host_time_s - first->host_time_s,
              double(second->frame_id - first->frame_id) / camera.frame_rate_hz(), 0.02);
}

TEST(AravisCamera, FakeInterfaceCameraDeliversMono16) {
  AravisCameraOptions options;
  options.pixel_format = "Mono16";
  options.region = cv::Rect(0, 0, 64, 48);
  AravisCamera camera("Fake_1", options);
  camera.StartAcquisition();
  auto image = camera.Pop(2.0);
  ASSERT_TRUE(image);
  ASSERT_EQ(image->image.type(), CV_16UC1);
  // The 16-bit ramp carries the 8-bit ramp in its high byte.
  cv::Mat high(image->image.size(), CV_8UC1);
  image->image.forEach<std::uint16_t>(
      [&](std::uint16_t& value, const int* at) { high.at<std::uint8_t>(at[0], at[1]) = value >> 8; });
  ExpectDiagonalRamp8(high);
  EXPECT_EQ(high.at<std::uint8_t>(0, 0), image->frame_id % 255);
}

TEST(AravisCamera, UnknownCameraIsAClearError) {
  try {
    AravisCamera camera("NoSuchCamera42", {});
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("NoSuchCamera42"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("seen"), std::string::npos) << e.what();
  }
}

TEST(AravisCamera, RejectsANonMonoFormat) {
  AravisCameraOptions options;
  options.pixel_format = "RGB8";
  EXPECT_THROW(AravisCamera("Fake_1", options), SourceError);
}

TEST(TriggerMode, RoundTripsNames) {
  for (auto mode : {TriggerMode::kFreeRun, TriggerMode::kSoftware, TriggerMode::kHardware})
    EXPECT_EQ(TriggerModeFromString(ToString(mode)), mode);
  EXPECT_THROW(TriggerModeFromString("sometimes"), std::invalid_argument);
}

class AravisStereo : public ::testing::Test {
 protected:
  void SetUp() override {
    gv_ = std::make_unique<FakeGvCamera>(kGvSerial);
    ASSERT_TRUE(gv_->ready()) << "arv-fake-gv-camera-0.8 did not start on 127.0.0.1 "
                                 "(is another one holding UDP port 3956?)";
  }
  AravisStereoOptions Options(TriggerMode trigger) {
    AravisStereoOptions options;
    options.camera.pixel_format = "Mono8";
    options.camera.region = cv::Rect(0, 0, 128, 96);
    options.camera.trigger = trigger;
    return options;
  }
  std::unique_ptr<FakeGvCamera> gv_;
};

TEST_F(AravisStereo, SoftwareTriggerPairsEveryRound) {
  // Left: the GigE process found by serial; right: the in-process fake camera.
  AravisStereoSource source(kGvSerial, "Fake_1", Options(TriggerMode::kSoftware));
  EXPECT_EQ(source.left_info().protocol, "GigEVision");
  EXPECT_NE(source.Describe().find(kGvSerial), std::string::npos);
  double previous = -1.0;
  for (int i = 0; i < 5; ++i) {
    auto frame = source.Next();
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->index, i);
    EXPECT_EQ(frame->name, (i < 10 ? "00000" : "0000") + std::to_string(i));
    EXPECT_EQ(frame->left.size(), cv::Size(128, 96));
    EXPECT_EQ(frame->right.size(), cv::Size(128, 96));
    ExpectDiagonalRamp8(frame->left);
    ExpectDiagonalRamp8(frame->right);
    EXPECT_LE(std::abs(frame->timestamp_left - frame->timestamp_right), 0.05);
    EXPECT_GT(frame->timestamp(), previous);
    previous = frame->timestamp();
  }
}

TEST_F(AravisStereo, FreeRunningCamerasPairWithinHalfAPeriod) {
  AravisStereoSource source(kGvSerial, "Fake_1", Options(TriggerMode::kFreeRun));
  EXPECT_NEAR(source.pairer().tolerance_s(), 0.5 / 25.0, 1e-6);  // fake cameras run at 25 Hz
  for (int i = 0; i < 6; ++i) {
    auto frame = source.Next();
    ASSERT_TRUE(frame);
    EXPECT_LE(std::abs(frame->timestamp_left - frame->timestamp_right), 0.5 / 25.0 + 1e-9);
  }
}

TEST_F(AravisStereo, ACameraThatDisappearsEndsTheSourceWithItsName) {
  AravisStereoOptions options = Options(TriggerMode::kFreeRun);
  options.give_up_after_s = 1.5;
  auto source = std::make_unique<AravisStereoSource>(kGvSerial, "Fake_1", options);
  ASSERT_TRUE(source->Next());
  gv_->Kill();
  const auto start = std::chrono::steady_clock::now();
  try {
    for (int i = 0; i < 100; ++i) source->Next();  // frames already in flight may still pair
    FAIL() << "the source kept delivering after its left camera was killed";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find(kGvSerial), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("stopped answering"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("left"), std::string::npos) << e.what();
  }
  // 1.5 s give-up plus detection; generous for a loaded machine.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 8.0);
  source.reset();  // stopping a vanished camera must neither crash nor hang
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

TEST_F(AravisStereo, ACameraRestartedMidStreamIsReopenedAndPairsResume) {
  AravisStereoSource source(kGvSerial, "Fake_1", Options(TriggerMode::kFreeRun));
  auto health = source.health();
  // The capture thread, as the pipeline runs it: Next() waits out the outage.
  std::atomic<int> frames{0}, frames_after_reconnect{0};
  std::thread capture([&] {
    while (auto frame = source.Next()) {
      ++frames;
      if (health->Snapshot().cameras[0].reconnects > 0) ++frames_after_reconnect;
    }
  });
  auto wait_until = [](double timeout_s, auto done) {
    const auto start = std::chrono::steady_clock::now();
    while (!done() && SecondsSince(start) < timeout_s) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return SecondsSince(start);
  };
  wait_until(5.0, [&] { return frames >= 3; });
  ASSERT_GE(frames, 3);
  gv_->Kill();
  const double lost_after_s = wait_until(3.0, [&] { return health->Snapshot().cameras[0].state == "lost"; });
  const std::string lost_text = health->Snapshot().StatusText();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const int frames_during_outage = frames;
  gv_->Start();
  const bool restarted = gv_->ready();
  const double back_after_s = wait_until(5.0, [&] { return frames_after_reconnect > 0; });
  source.Interrupt();
  capture.join();
  ASSERT_TRUE(restarted);
  EXPECT_LT(lost_after_s, 1.0);
  EXPECT_NE(lost_text.find(kGvSerial), std::string::npos) << lost_text;
  EXPECT_NE(lost_text.find("left"), std::string::npos) << lost_text;
  EXPECT_NE(lost_text.find("LOST"), std::string::npos) << lost_text;
  EXPECT_GT(frames_after_reconnect, 0) << "pairs did not resume after the camera came back";
  EXPECT_LT(back_after_s, 3.0);
  EXPECT_EQ(health->Snapshot().cameras[0].reconnects, 1);
  EXPECT_LE(frames_during_outage, frames - frames_after_reconnect);
  std::printf("outage reported after %.2f s; pairs back %.2f s after the restart was discoverable\n",
              lost_after_s, back_after_s);
}

TEST_F(AravisStereo, SameCameraUnderTwoNamesIsRefusedBeforeOpening) {
  const auto start = std::chrono::steady_clock::now();
  try {
    AravisStereoSource source(kGvSerial, "127.0.0.1", Options(TriggerMode::kFreeRun));
    FAIL() << "one camera was opened as left and right";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("same camera"), std::string::npos) << e.what();
  }
  EXPECT_LT(SecondsSince(start), 2.0);
}

TEST_F(AravisStereo, ACameraInUseIsRefusedAtOnce) {
  AravisCamera holder(kGvSerial, {});  // holds control access, as another program would
  const auto start = std::chrono::steady_clock::now();
  try {
    AravisCamera second(kGvSerial, {});
    FAIL() << "a camera in use was opened";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos) << e.what();
  }
  EXPECT_LT(SecondsSince(start), 2.0);
}

TEST_F(AravisStereo, ARefusedPixelFormatIsRestoredAndTheCameraStaysUsable) {
  {
    AravisCameraOptions options;
    options.pixel_format = "Mono16";
    AravisCamera camera(kGvSerial, options);  // accepted: the camera keeps Mono16
  }
  AravisCameraOptions bayer;
  bayer.pixel_format = "BayerRG8";  // the fake camera takes it, the tracker cannot use it
  try {
    AravisCamera camera(kGvSerial, bayer);
    FAIL() << "a colour format was accepted";
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("BayerRG8"), std::string::npos) << e.what();
  }
  // What the camera had before the refused request, not BayerRG8, and it streams.
  AravisCamera camera(kGvSerial, {});
  EXPECT_EQ(camera.pixel_format(), "Mono16");
  camera.StartAcquisition();
  auto image = camera.Pop(2.0);
  ASSERT_TRUE(image);
  EXPECT_EQ(image->image.type(), CV_16UC1);
}

TEST_F(AravisStereo, SettingsAreReadBackAndClampsReported) {
  AravisCameraOptions options;
  options.frame_rate_hz = 100000.0;
  options.exposure_us = 2000.0;
  AravisCamera camera(kGvSerial, options);
  // The fake camera's AcquisitionFrameRate range ends at 1000 Hz (arv-fake-camera.xml).
  EXPECT_NEAR(camera.frame_rate_hz(), 1000.0, 1e-6);
  ASSERT_EQ(camera.warnings().size(), 1u);
  EXPECT_NE(camera.warnings()[0].find("asked 100000"), std::string::npos) << camera.warnings()[0];
  EXPECT_NEAR(camera.exposure_us(), 2000.0, 1e-6);
  bool listed = false;
  for (const auto& line : camera.settings()) listed |= line.find("ExposureTime 2000") != std::string::npos;
  EXPECT_TRUE(listed);
}

TEST(CaptureOptions, RefusesValuesNoCameraTakes) {
  CaptureOptions ok;
  EXPECT_NO_THROW(ValidateCaptureOptions(ok));
  for (auto bad : {-25.0, 0.0, std::nan("")}) {
    CaptureOptions o;
    o.frame_rate_hz = bad;
    EXPECT_THROW(ValidateCaptureOptions(o), std::invalid_argument);
    o = {};
    o.exposure_us = bad;
    EXPECT_THROW(ValidateCaptureOptions(o), std::invalid_argument);
  }
  CaptureOptions o;
  o.gain = -1.0;
  EXPECT_THROW(ValidateCaptureOptions(o), std::invalid_argument);
  o = {};
  o.give_up_after_s = -1.0;
  EXPECT_THROW(ValidateCaptureOptions(o), std::invalid_argument);
  o = {};
  o.trigger = TriggerMode::kHardware;
  o.trigger_source = "";
  EXPECT_THROW(ValidateCaptureOptions(o), std::invalid_argument);
}

TEST(DeviceClockMapper, FollowsTheSmallestArrivalDelay) {
  DeviceClockMapper mapper;
  // Device clock 1000 s behind the host; arrival delays 3, 1, 2 ms: the mapped times keep the
  // device's spacing and sit 1 ms (the smallest delay) before arrival once it was seen.
  const double delays[] = {0.003, 0.001, 0.002};
  double mapped[3];
  for (int i = 0; i < 3; ++i) {
    const double device_s = 10.0 + 0.04 * i;
    mapped[i] = mapper.Map(device_s + 1000.0 + delays[i], std::uint64_t(device_s * 1e9));
  }
  EXPECT_NEAR(mapped[1] - (10.04 + 1000.0), 0.001, 1e-6);
  EXPECT_NEAR(mapped[2] - mapped[1], 0.04, 1e-5);
  // No device clock: host time.
  EXPECT_DOUBLE_EQ(mapper.Map(5.0, 0), 5.0);
}

TEST(AravisStereoSource, RefusesOneCameraTwice) {
  try {
    AravisStereoSource source("Fake_1", "Fake_1");
    FAIL();
  } catch (const SourceError& e) {
    EXPECT_NE(std::string(e.what()).find("Fake_1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
