// One GenICam camera (GigE Vision or USB3 Vision) through Aravis 0.8 (https://aravisproject.github.io/
// docs/aravis-0.8/): discovery, opening by id/serial/address, mono pixel formats, trigger modes, and
// images with host timestamps. Pixel format codes follow the GenICam PFNC (Pixel Format Naming
// Convention 2.x). Only built with Aravis (NIR_HAVE_ARAVIS); everything is reported as SourceError.
#pragma once

#ifdef NIR_HAVE_ARAVIS

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "Capture/capture_options.h"
#include "Capture/frame_source.h"

namespace nir {

struct AravisDeviceInfo {
  std::string id;        // Aravis device id, e.g. "Aravis-Fake-LEFT01" or "Fake_1"
  std::string protocol;  // "GigEVision", "USB3Vision", "Fake"
  std::string vendor;
  std::string model;
  std::string serial;
  std::string address;   // IP address for GigE, empty otherwise
  std::string physical_id;
};

// The cameras Aravis discovers now. include_fake_interface adds Aravis's built-in in-process fake
// camera ("Fake_1"), which exists for testing.
std::vector<AravisDeviceInfo> ListAravisCameras(bool include_fake_interface = false);

// Finds the one camera that `query` names: its device id, serial number, address or physical id.
// nullopt if none matches; throws SourceError if several do (the message lists them).
std::optional<AravisDeviceInfo> FindAravisCamera(const std::vector<AravisDeviceInfo>& cameras,
                                                 const std::string& query);

struct AravisCameraOptions {
  // GenICam PixelFormat to set ("Mono8", "Mono12", "Mono16", ...); empty keeps the camera's, which
  // must then be a supported mono format.
  std::string pixel_format;
  std::optional<double> frame_rate_hz;     // free-run rate
  std::optional<double> exposure_us;
  std::optional<double> gain;
  std::optional<cv::Rect> region;          // sensor region of interest
  TriggerMode trigger = TriggerMode::kFreeRun;
  std::string hardware_trigger_source = "Line0";
  int stream_buffers = 8;
  // GigE: refuse a camera another program controls at once (one GVCP register read) instead of
  // waiting out Aravis's control-request retries.
  bool refuse_if_in_use = true;
};

// GigE Vision bootstrap register read over GVCP (GigE Vision 2.0, section 16: READREG_CMD 0x0080 to UDP
// port 3956). nullopt when the camera does not answer within timeout_s. Used to probe a camera
// cheaply: whether it is there, and who controls it (CCP, 0x0A00).
std::optional<std::uint32_t> ReadGvcpRegister(const std::string& address, std::uint32_t register_address,
                                              double timeout_s);
constexpr std::uint32_t kGvcpControlChannelPrivilege = 0x0A00;

// One image as it left the camera.
struct CameraImage {
  cv::Mat image;                        // CV_8UC1 or CV_16UC1, owns its pixels
  double host_time_s = 0.0;             // host clock (Aravis system timestamp), same for all cameras
  std::uint64_t device_timestamp_ns = 0;  // camera clock; not comparable across cameras
  std::uint64_t frame_id = 0;
  // Losses of this camera noticed before this image (see AravisCamera::Pop).
  std::uint64_t frames_missing_before = 0;
};

// What one camera lost, since it was opened.
struct CameraLosses {
  std::uint64_t incomplete = 0;  // buffers Aravis delivered with missing packets (packet loss)
  std::uint64_t missing = 0;     // frame ids never delivered at all (gaps in the id sequence)
};

// Mono pixels of one Aravis buffer as an OpenCV image (copied). Mono8 -> CV_8UC1; Mono10, Mono12,
// Mono14 (unpacked, little endian) are shifted to the top of 16 bits so that all 16-bit images share
// one intensity scale; Mono16 -> CV_16UC1 unchanged. Throws SourceError naming the format for
// packed or colour formats, and naming the sizes when `size` is too small for width x height.
cv::Mat MonoBufferToMat(const void* data, std::size_t size, int width, int height,
                        std::uint32_t pfnc_pixel_format);
// PFNC name of a pixel format code, e.g. "Mono12"; "0x..." when unknown.
std::string PixelFormatName(std::uint32_t pfnc_pixel_format);

class AravisCamera {
 public:
  // Opens and configures the camera that `query` names (see FindAravisCamera); ids starting with
  // "Fake" enable Aravis's fake interface. Throws SourceError: not found (the message lists the
  // cameras seen), in use by another program, cannot be opened, a setting the camera rejects, or a
  // non-mono pixel format. On any refusal the settings already written are restored to what the
  // camera had, so a refused request never leaves the camera unusable for the next run.
  // `cameras`: a fresh ListAravisCameras() result to resolve against, saving a discovery round
  // (about a second on GigE); discovers when null.
  AravisCamera(const std::string& query, const AravisCameraOptions& options,
               const std::vector<AravisDeviceInfo>* cameras = nullptr);
  ~AravisCamera();
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  // The settings as the camera took them (read back after writing), one line each, e.g.
  // "AcquisitionFrameRate 1000 Hz (asked 100000: clamped)"; `warnings` are the clamped ones.
  const std::vector<std::string>& settings() const;
  const std::vector<std::string>& warnings() const;

  void StartAcquisition();
  void StopAcquisition();
  void SoftwareTrigger();
  // The next complete image, or nullopt when none arrived within timeout_s. Incomplete buffers
  // (lost packets) are dropped and counted, as are gaps in the frame ids. Throws SourceError when the camera's control
  // connection is lost.
  std::optional<CameraImage> Pop(double timeout_s);

  const AravisDeviceInfo& info() const;
  std::string Describe() const;       // "LEFT01 (Aravis Fake, GigEVision 127.0.0.1) Mono8 512x512"
  std::string pixel_format() const;
  int width() const;
  int height() const;
  double frame_rate_hz() const;       // the camera's configured free-run rate; 0 if unknown
  bool lost() const;                  // control connection lost (GigE heartbeat failed)
  // Declares the camera gone (e.g. it stopped delivering): later calls fail fast, and stopping or
  // closing does not wait on a device that no longer answers.
  void MarkLost();
  std::uint64_t incomplete_buffers() const;
  CameraLosses losses() const;
  double exposure_us() const;  // read back; 0 if unknown
  double gain() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
