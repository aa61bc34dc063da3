// A FrameSource from two Aravis cameras, supervised: both stream (free-run, a shared hardware trigger
// line, or a software trigger fired on both per frame), and their images are paired by frame id
// (triggered modes) or by timestamp (TimestampPairer), device timestamps mapped to the host clock
// where the cameras have them. It never delivers a half pair.
//
// A camera that stops delivering is reported (CaptureHealth: which camera, why) and, when it is gone,
// released and reopened with backoff while Next() keeps waiting, so the stream resumes by itself after
// a cable is plugged back or a camera restarted; the caller sees no frames meanwhile (a tracker
// reports its tools missing). Only after `give_up_after_s` of outage (0: never) does Next() throw a
// SourceError naming the camera. Every loss is counted per camera: incomplete buffers (packet loss),
// frame ids never delivered, images with no partner.
#pragma once

#ifdef NIR_HAVE_ARAVIS

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "Capture/aravis_camera.h"
#include "Capture/capture_health.h"
#include "Capture/capture_options.h"
#include "Capture/frame_source.h"
#include "Capture/timestamp_pairer.h"

namespace nir {

struct AravisStereoOptions {
  AravisCameraOptions camera;  // applied to both cameras
  // Largest |t_left - t_right| of a pair; 0 picks half the frame period (free-run/hardware) or
  // 50 ms (software trigger, where each pair is one trigger round).
  double pairing_tolerance_s = 0.0;
  // A camera without a complete image for this long is declared stopped; 0: max(0.5 s, 5 periods).
  double outage_after_s = 0.0;
  // A camera stopped for this long ends the source with a SourceError; 0: never (keep reopening).
  double give_up_after_s = 0.0;
};
// Camera options from the shared capture options.
AravisStereoOptions MakeAravisStereoOptions(const CaptureOptions& capture);

// Maps a camera's device timestamps onto the host clock: host = device + offset, the offset being the
// smallest host-minus-device difference seen (arrival delay is never negative), allowed to creep up
// slowly so that a drifting camera clock is followed. The classic minimum-delay clock-offset
// estimate (Paxson 1998, "On calibrating measurements of packet transit times"). Falls back to host
// time when the device clock is absent (0) or its intervals do not follow the host's; re-anchors
// when it disagrees by more than `max_disagreement_s`.
class DeviceClockMapper {
 public:
  explicit DeviceClockMapper(double max_disagreement_s = 0.05, double creep = 2e-4)
      : max_disagreement_s_(max_disagreement_s), creep_(creep) {}
  double Map(double host_s, std::uint64_t device_ns);
  void Reset() { offset_.reset(); disagreements_ = 0; }

 private:
  double max_disagreement_s_, creep_;
  std::optional<double> offset_;
  double last_host_s_ = 0.0, last_device_s_ = 0.0;
  int disagreements_ = 0;
};

class AravisStereoSource : public FrameSource {
 public:
  // Resolves both names first (the same device under two names is refused before either is opened),
  // then opens both cameras (see AravisCamera) and starts acquisition. Throws SourceError.
  AravisStereoSource(const std::string& left_query, const std::string& right_query,
                     const AravisStereoOptions& options = {});
  ~AravisStereoSource() override;

  // Next pair; names are 6-digit indices, timestamps are host seconds since the first pair's
  // earlier image (so never negative). nullopt once Interrupt() was called.
  std::optional<StereoFrame> Next() override;
  void Interrupt() override { interrupted_ = true; }
  std::string Describe() const override;

  // Null while that camera is being reopened (capture thread only).
  const AravisCamera* left() const { return sides_[0].camera.get(); }
  const AravisCamera* right() const { return sides_[1].camera.get(); }
  const AravisDeviceInfo& left_info() const { return sides_[0].info; }
  const AravisDeviceInfo& right_info() const { return sides_[1].info; }
  const TimestampPairer& pairer() const { return *pairer_; }
  std::shared_ptr<const CaptureHealth> health() const { return health_; }
  // The settings each camera took, and the clamps warned about (at opening).
  std::vector<std::string> settings_report() const;

 private:
  using Clock = std::chrono::steady_clock;
  struct Side {
    std::string label;  // "left" / "right"
    std::string query;
    AravisDeviceInfo info;
    std::unique_ptr<AravisCamera> camera;
    DeviceClockMapper clock;
    Clock::time_point last_image;
    std::uint64_t incomplete_at_last_image = 0;
    CameraLosses earlier;  // of the camera objects already released
    bool down = false;
    std::string state = "streaming", reason;
    Clock::time_point next_attempt;
    double backoff_s = 0.2;
    int attempts = 0, reconnects = 0;
    std::uint64_t images = 0;
    std::string Name() const;
    CameraLosses losses() const;
  };
  bool Pull(Side& side, bool is_left, double timeout_s);
  void TriggerBoth();
  void CheckSilence(Side& side);
  void GoDown(Side& side, const std::string& reason);
  void TryReopen(Side& side, bool is_left);
  void PublishHealth(bool changed);
  void RecordSkew(double skew_s);

  AravisStereoOptions options_;
  Side sides_[2];
  std::optional<TimestampPairer> pairer_;  // tolerance known once the cameras are open
  std::shared_ptr<CaptureHealth> health_ = std::make_shared<CaptureHealth>();
  std::atomic<bool> interrupted_{false};
  double period_s_ = 0.0;  // of the faster camera; 0 if unknown
  double outage_after_s_ = 0.5;
  std::int64_t next_index_ = 0;
  std::optional<double> first_time_s_;
  Clock::time_point last_trigger_, last_health_, last_reopen_end_{};
  std::deque<std::pair<Clock::time_point, double>> skews_;  // recent (when, left - right)
  std::uint64_t pairs_ = 0;
  std::string warning_;
  Clock::time_point last_sync_warning_{};
  std::uint64_t generation_ = 0;
  double skew_abs_max_s_ = 0.0;
};

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
