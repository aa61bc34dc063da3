// Two Aravis cameras as one supervised stereo FrameSource (see aravis_stereo_source.h).
#ifdef NIR_HAVE_ARAVIS

#include "Capture/aravis_stereo_source.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <thread>

#include <fmt/format.h>

namespace nir {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

bool IsGigE(const AravisDeviceInfo& info) {
  return info.protocol == "GigEVision" && !info.address.empty() && info.address != "0.0.0.0";
}

}  // namespace

AravisStereoOptions MakeAravisStereoOptions(const CaptureOptions& capture) {
  ValidateCaptureOptions(capture);
  AravisStereoOptions options;
  options.camera.pixel_format = capture.pixel_format;
  options.camera.frame_rate_hz = capture.frame_rate_hz;
  options.camera.exposure_us = capture.exposure_us;
  options.camera.gain = capture.gain;
  options.camera.trigger = capture.trigger;
  options.camera.hardware_trigger_source = capture.trigger_source;
  options.give_up_after_s = capture.give_up_after_s;
  return options;
}

double DeviceClockMapper::Map(double host_s, std::uint64_t device_ns) {
  if (device_ns == 0 || disagreements_ > 3) return host_s;
  const double device_s = 1e-9 * double(device_ns);
  // A device clock whose intervals do not follow the host's (wrong tick rate, resets) is not used.
  if (offset_ && std::abs((device_s - last_device_s_) - (host_s - last_host_s_)) >
                     0.5 * std::abs(host_s - last_host_s_) + 0.005)
    ++disagreements_;
  last_device_s_ = device_s;
  const double candidate = host_s - device_s;
  if (!offset_ || candidate < *offset_ || candidate - *offset_ > max_disagreement_s_) {
    offset_ = candidate;
  } else {
    *offset_ = std::min(candidate, *offset_ + creep_ * std::max(0.0, host_s - last_host_s_));
  }
  last_host_s_ = host_s;
  return device_s + *offset_;
}

std::string AravisStereoSource::Side::Name() const {
  if (!info.serial.empty()) return info.serial;
  return query;
}

CameraLosses AravisStereoSource::Side::losses() const {
  CameraLosses total = earlier;
  if (camera) {
    const CameraLosses now = camera->losses();
    total.incomplete += now.incomplete;
    total.missing += now.missing;
  }
  return total;
}

AravisStereoSource::AravisStereoSource(const std::string& left_query, const std::string& right_query,
                                       const AravisStereoOptions& options)
    : options_(options) {
  if (left_query == right_query)
    throw SourceError("left and right camera are both '" + left_query + "'");
  if (options.give_up_after_s < 0.0) throw SourceError("give-up-after must be >= 0 s");
  const bool fake = left_query.rfind("Fake", 0) == 0 || right_query.rfind("Fake", 0) == 0;
  const auto cameras = ListAravisCameras(fake);  // one discovery round for both
  sides_[0].label = "left";
  sides_[1].label = "right";
  sides_[0].query = left_query;
  sides_[1].query = right_query;
  // The same device under two names is refused before either is opened: opening it twice would
  // otherwise end in a control-access timeout seconds later.
  std::optional<AravisDeviceInfo> found[2] = {FindAravisCamera(cameras, left_query),
                                              FindAravisCamera(cameras, right_query)};
  if (found[0] && found[1] && found[0]->id == found[1]->id)
    throw SourceError("'" + left_query + "' and '" + right_query + "' are the same camera (" +
                      found[0]->id + (found[0]->address.empty() ? "" : ", " + found[0]->address) + ")");
  for (int i = 0; i < 2; ++i) {
    sides_[i].camera = std::make_unique<AravisCamera>(sides_[i].query, options.camera, &cameras);
    sides_[i].info = sides_[i].camera->info();
  }
  if (sides_[0].info.id == sides_[1].info.id)
    throw SourceError("'" + left_query + "' and '" + right_query + "' are the same camera (" +
                      sides_[0].info.id + ")");
  const AravisCamera& l = *sides_[0].camera;
  const AravisCamera& r = *sides_[1].camera;
  if (l.width() != r.width() || l.height() != r.height())
    throw SourceError("camera image sizes differ: left " + l.Describe() + ", right " + r.Describe());

  const double rate = std::max(l.frame_rate_hz(), r.frame_rate_hz());
  period_s_ = rate > 0.0 ? 1.0 / rate : 0.0;
  double tolerance = options.pairing_tolerance_s;
  const TriggerMode trigger = options.camera.trigger;
  if (tolerance <= 0.0) {
    if (trigger == TriggerMode::kSoftware) tolerance = 0.05;
    else tolerance = rate > 0.0 ? 0.5 / rate : 0.01;
  }
  // Triggered cameras expose together: pair them by frame id, cross-checked with time.
  pairer_.emplace(tolerance, 16, trigger != TriggerMode::kFreeRun);
  outage_after_s_ = options.outage_after_s > 0.0 ? options.outage_after_s
                                                 : std::max(0.5, period_s_ > 0 ? 5.0 * period_s_ : 0.5);
  if (trigger == TriggerMode::kSoftware) outage_after_s_ = std::max(outage_after_s_, 0.5);
  for (auto& side : sides_) side.last_image = Clock::now();
  sides_[0].camera->StartAcquisition();
  sides_[1].camera->StartAcquisition();
  if (trigger == TriggerMode::kSoftware) TriggerBoth();
  PublishHealth(true);
}

AravisStereoSource::~AravisStereoSource() {
  // Errors while stopping a camera that is already gone must not escape a destructor.
  for (auto& side : sides_) {
    try {
      if (side.camera) side.camera->StopAcquisition();
    } catch (const SourceError&) {
    }
  }
}

std::vector<std::string> AravisStereoSource::settings_report() const {
  std::vector<std::string> lines;
  for (const auto& side : sides_) {
    if (!side.camera) continue;
    std::string line = side.label + " " + side.Name() + ":";
    for (const auto& s : side.camera->settings()) line += " " + s + ";";
    lines.push_back(line);
  }
  return lines;
}

void AravisStereoSource::TriggerBoth() {
  for (auto& side : sides_) {
    if (side.down || !side.camera) continue;
    try {
      side.camera->SoftwareTrigger();
    } catch (const SourceError& e) {
      GoDown(side, e.what());
    }
  }
  last_trigger_ = Clock::now();
}

bool AravisStereoSource::Pull(Side& side, bool is_left, double timeout_s) {
  if (side.down || !side.camera) return false;
  std::optional<CameraImage> image;
  try {
    image = side.camera->Pop(timeout_s);
  } catch (const SourceError& e) {
    GoDown(side, e.what());
    return false;
  }
  if (!image) return false;
  side.last_image = Clock::now();
  side.incomplete_at_last_image = side.camera->losses().incomplete;
  ++side.images;
  if (side.state != "streaming") {
    side.state = "streaming";
    side.reason.clear();
    PublishHealth(true);
  }
  const double t = side.clock.Map(image->host_time_s, image->device_timestamp_ns);
  TimedImage timed{t, std::move(image->image), image->frame_id};
  if (is_left)
    pairer_->PushLeft(std::move(timed));
  else
    pairer_->PushRight(std::move(timed));
  return true;
}

void AravisStereoSource::GoDown(Side& side, const std::string& reason) {
  if (side.down) return;
  spdlog::warn("{} camera {} lost: {}; reopening it", side.label, side.Name(), reason);
  side.down = true;
  side.state = "lost";
  side.reason = reason;
  side.attempts = 0;
  side.backoff_s = 0.2;
  side.next_attempt = Clock::now();
  if (side.camera) {
    const CameraLosses lost = side.camera->losses();
    side.earlier.incomplete += lost.incomplete;
    side.earlier.missing += lost.missing;
    side.camera->MarkLost();  // release without waiting on a device that may not answer
    side.camera.reset();
  }
  (&side == &sides_[0]) ? pairer_->ClearLeft() : pairer_->ClearRight();
  pairer_->Rebase();
  PublishHealth(true);
}

void AravisStereoSource::CheckSilence(Side& side) {
  if (side.down || !side.camera) return;
  // Time spent reopening the other camera (this one was not read meanwhile) is not silence.
  const double silent = std::min(SecondsSince(side.last_image), SecondsSince(last_reopen_end_));
  if (silent < outage_after_s_) return;
  const TriggerMode trigger = options_.camera.trigger;
  const std::uint64_t incomplete = side.camera->losses().incomplete - side.incomplete_at_last_image;
  std::string state = "stalled", reason;
  bool reopen = false;
  if (side.camera->lost()) {
    reason = "control connection lost";
    reopen = true;
  } else if (incomplete > 0) {
    reason = fmt::format("packet loss: {} incomplete frames and no complete one for {:.1f} s", incomplete, silent);
  } else if (IsGigE(side.info) && !ReadGvcpRegister(side.info.address, kGvcpControlChannelPrivilege, 0.1)) {
    reason = "stopped answering";
    reopen = true;
  } else if (trigger == TriggerMode::kHardware) {
    reason = "no trigger arriving on " + options_.camera.hardware_trigger_source;
  } else {
    reason = fmt::format("answers but sends no images for {:.1f} s", silent);
    // A camera that lost us as controller (e.g. paused past its heartbeat timeout) streams no more.
    reopen = silent > std::max(2.0, 4.0 * outage_after_s_);
  }
  if (reopen) {
    GoDown(side, reason);
    return;
  }
  if (side.state != state || side.reason.rfind(reason.substr(0, 12), 0) != 0) {
    if (side.state == "streaming") spdlog::warn("{} camera {}: {}", side.label, side.Name(), reason);
    side.state = state;
    side.reason = reason;
    PublishHealth(true);
  }
}

void AravisStereoSource::TryReopen(Side& side, bool is_left) {
  if (!side.down || Clock::now() < side.next_attempt) return;
  struct MarkEnd {
    Clock::time_point& end;
    ~MarkEnd() { end = Clock::now(); }
  } mark_end{last_reopen_end_};
  ++side.attempts;
  std::string why;
  try {
    if (IsGigE(side.info)) {
      // A cheap probe first: opening a camera that is not there waits out GVCP retries.
      const auto ccp = ReadGvcpRegister(side.info.address, kGvcpControlChannelPrivilege, 0.1);
      if (!ccp) throw SourceError("not answering at " + side.info.address);
      if (*ccp != 0) throw SourceError("answering, control still held (by its previous session or another program)");
    }
    const std::vector<AravisDeviceInfo> known{side.info};
    auto camera = std::make_unique<AravisCamera>(IsGigE(side.info) ? side.info.address : side.query,
                                                 options_.camera, IsGigE(side.info) ? &known : nullptr);
    camera->StartAcquisition();
    if (options_.camera.trigger == TriggerMode::kSoftware) camera->SoftwareTrigger();
    side.camera = std::move(camera);
  } catch (const SourceError& e) {
    why = e.what();
  }
  if (!side.camera) {
    side.next_attempt = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(side.backoff_s));
    side.backoff_s = std::min(1.0, side.backoff_s * 2.0);
    if (side.attempts == 1 || side.attempts % 10 == 0)
      spdlog::info("{} camera {}: reopening, attempt {}: {}", side.label, side.Name(), side.attempts, why);
    PublishHealth(false);
    return;
  }
  const double down_for = SecondsSince(side.last_image);
  side.down = false;
  side.state = "streaming";
  side.reason.clear();
  ++side.reconnects;
  side.clock.Reset();
  side.last_image = Clock::now();
  side.incomplete_at_last_image = 0;
  pairer_->Rebase();
  (is_left ? pairer_->ClearRight() : pairer_->ClearLeft());  // the partner's queued images are stale
  spdlog::info("{} camera {} back after {:.1f} s ({} attempts)", side.label, side.Name(), down_for, side.attempts);
  PublishHealth(true);
}

void AravisStereoSource::RecordSkew(double skew_s) {
  const auto now = Clock::now();
  ++pairs_;
  skews_.emplace_back(now, skew_s);
  while (!skews_.empty() && std::chrono::duration<double>(now - skews_.front().first).count() > 2.0)
    skews_.pop_front();
  skew_abs_max_s_ = std::max(skew_abs_max_s_, std::abs(skew_s));
  if (options_.camera.trigger != TriggerMode::kFreeRun || period_s_ <= 0.0 || skews_.size() < 10) return;
  if (std::chrono::duration<double>(now - skews_.front().first).count() < 1.0) return;
  double lo = skews_.front().second, hi = lo;
  for (const auto& s : skews_) lo = std::min(lo, s.second), hi = std::max(hi, s.second);
  // Free-running cameras drift apart unless their clocks agree; beyond a tenth of a period the
  // stereo pairs mix exposure times noticeably for a moving tool.
  if (hi - lo > 0.1 * period_s_ && (last_sync_warning_ == Clock::time_point{} ||
                                    std::chrono::duration<double>(now - last_sync_warning_).count() > 30.0)) {
    last_sync_warning_ = now;
    warning_ = fmt::format(
        "cameras not synchronised: left-right skew drifts {:.1f} ms over {:.1f} s (more than a tenth of the "
        "{:.1f} ms period); wire both to one hardware trigger (--trigger hardware --trigger-source Line0)",
        1e3 * (hi - lo), std::chrono::duration<double>(now - skews_.front().first).count(), 1e3 * period_s_);
    spdlog::warn("{}", warning_);
    PublishHealth(true);
  }
}

void AravisStereoSource::PublishHealth(bool changed) {
  if (changed) ++generation_;
  last_health_ = Clock::now();
  double mean = 0.0, lo = 0.0, hi = 0.0;
  if (!skews_.empty()) {
    lo = hi = skews_.front().second;
    for (const auto& s : skews_) mean += s.second, lo = std::min(lo, s.second), hi = std::max(hi, s.second);
    mean /= double(skews_.size());
  }
  health_->Update([&](CaptureHealthSnapshot& h) {
    h.cameras.resize(2);
    for (int i = 0; i < 2; ++i) {
      const Side& side = sides_[i];
      CameraHealth& c = h.cameras[i];
      c.side = side.label;
      c.name = side.Name();
      c.state = side.state;
      c.reason = side.reason;
      c.down_for_s = side.state == "streaming" ? 0.0 : SecondsSince(side.last_image);
      c.reconnects = side.reconnects;
      c.reopen_attempts = side.attempts;
      c.images = side.images;
      const CameraLosses losses = side.losses();
      c.incomplete = losses.incomplete;
      c.missing = losses.missing;
      c.unpaired = i == 0 ? pairer_->dropped_left() : pairer_->dropped_right();
    }
    h.pairs = pairs_;
    h.skew_ms = 1e3 * mean;
    h.skew_abs_max_ms = 1e3 * skew_abs_max_s_;
    h.skew_spread_ms = 1e3 * (hi - lo);
    h.warning = warning_;
    h.generation = generation_;
  });
}

std::optional<StereoFrame> AravisStereoSource::Next() {
  const bool software = options_.camera.trigger == TriggerMode::kSoftware;
  // A software trigger round lost by one camera is retried after this long.
  const double retrigger_s = 0.25;
  while (true) {
    if (interrupted_) return std::nullopt;
    if (auto pair = pairer_->PopPair()) {
      if (!first_time_s_) first_time_s_ = std::min(pair->first.time_s, pair->second.time_s);
      StereoFrame frame;
      frame.index = next_index_++;
      char name[32];
      std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(frame.index));
      frame.name = name;
      frame.timestamp_left = pair->first.time_s - *first_time_s_;
      frame.timestamp_right = pair->second.time_s - *first_time_s_;
      frame.frame_id_left = pair->first.frame_id;
      frame.frame_id_right = pair->second.frame_id;
      frame.left = std::move(pair->first.image);
      frame.right = std::move(pair->second.image);
      RecordSkew(pair->first.time_s - pair->second.time_s);
      if (software) TriggerBoth();  // the next exposure runs while the caller processes this one
      if (SecondsSince(last_health_) > 0.1) PublishHealth(false);
      return frame;
    }
    for (int i = 0; i < 2; ++i) {
      Side& side = sides_[i];
      TryReopen(side, i == 0);
      CheckSilence(side);
      if (side.state != "streaming" && options_.give_up_after_s > 0.0 &&
          SecondsSince(side.last_image) > options_.give_up_after_s)
        throw SourceError(fmt::format("{} camera {} {} for {:.1f} s: {} (giving up after {:g} s)", side.label,
                                      side.Name(), side.down ? "gone" : "without images",
                                      SecondsSince(side.last_image), side.reason, options_.give_up_after_s));
    }
    if (SecondsSince(last_health_) > 0.1) PublishHealth(false);
    if (software && SecondsSince(last_trigger_) > retrigger_s) TriggerBoth();
    // Wait briefly on a side with nothing queued, only drain a side that has: both streams keep
    // flowing, and the pairer drops what cannot pair.
    const bool left_pulled = Pull(sides_[0], true, pairer_->left_pending() ? 0.0 : 0.02);
    const bool right_pulled = Pull(sides_[1], false, pairer_->right_pending() ? 0.0 : 0.02);
    if (!left_pulled && !right_pulled && (sides_[0].down || sides_[1].down) &&
        (sides_[0].down || !sides_[0].camera) && (sides_[1].down || !sides_[1].camera))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string AravisStereoSource::Describe() const {
  std::ostringstream out;
  out << "Aravis stereo: left " << (sides_[0].camera ? sides_[0].camera->Describe() : sides_[0].Name())
      << ", right " << (sides_[1].camera ? sides_[1].camera->Describe() : sides_[1].Name())
      << ", paired " << (options_.camera.trigger == TriggerMode::kFreeRun ? "by time" : "by frame id")
      << " within " << pairer_->tolerance_s() * 1e3 << " ms";
  return out.str();
}

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
