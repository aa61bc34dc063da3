// Two Aravis cameras as one stereo FrameSource, paired by host timestamp (timestamp_pairer.h).
#ifdef NIR_HAVE_ARAVIS

#include "Capture/aravis_stereo_source.h"

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace nir {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

AravisStereoSource::AravisStereoSource(const std::string& left_query, const std::string& right_query,
                                       const AravisStereoOptions& options)
    : options_(options) {
  if (left_query == right_query)
    throw SourceError("left and right camera are both '" + left_query + "'");
  if (!(options.frame_timeout_s > 0.0)) throw SourceError("frame timeout must be > 0 s");
  const bool fake = left_query.rfind("Fake", 0) == 0 || right_query.rfind("Fake", 0) == 0;
  const auto cameras = ListAravisCameras(fake);  // one discovery round for both
  left_ = std::make_unique<AravisCamera>(left_query, options.camera, &cameras);
  right_ = std::make_unique<AravisCamera>(right_query, options.camera, &cameras);
  if (left_->info().id == right_->info().id)
    throw SourceError("'" + left_query + "' and '" + right_query + "' are the same camera (" +
                      left_->info().id + ")");
  if (left_->width() != right_->width() || left_->height() != right_->height())
    throw SourceError("camera image sizes differ: left " + left_->Describe() + ", right " +
                      right_->Describe());

  double tolerance = options.pairing_tolerance_s;
  if (tolerance <= 0.0) {
    if (options.camera.trigger == TriggerMode::kSoftware) {
      tolerance = 0.05;
    } else {
      const double rate = std::max(left_->frame_rate_hz(), right_->frame_rate_hz());
      tolerance = rate > 0.0 ? 0.5 / rate : 0.01;
    }
  }
  pairer_.emplace(tolerance);
  last_left_image_ = last_right_image_ = Clock::now();
  left_->StartAcquisition();
  right_->StartAcquisition();
  if (options.camera.trigger == TriggerMode::kSoftware) TriggerBoth();
}

AravisStereoSource::~AravisStereoSource() {
  // Errors while stopping a camera that is already gone must not escape a destructor.
  for (auto* camera : {left_.get(), right_.get()}) {
    try {
      if (camera) camera->StopAcquisition();
    } catch (const SourceError&) {
    }
  }
}

void AravisStereoSource::TriggerBoth() {
  left_->SoftwareTrigger();
  right_->SoftwareTrigger();
  last_trigger_ = Clock::now();
}

bool AravisStereoSource::Pull(AravisCamera& camera, bool is_left, double timeout_s) {
  auto image = camera.Pop(timeout_s);
  if (!image) return false;
  (is_left ? last_left_image_ : last_right_image_) = Clock::now();
  TimedImage timed{image->host_time_s, std::move(image->image), image->frame_id};
  if (is_left)
    pairer_->PushLeft(std::move(timed));
  else
    pairer_->PushRight(std::move(timed));
  return true;
}

std::optional<StereoFrame> AravisStereoSource::Next() {
  const bool software = options_.camera.trigger == TriggerMode::kSoftware;
  // A software trigger round lost by one camera is retried after this long.
  const double retrigger_s = std::min(0.5, options_.frame_timeout_s / 2.0);
  const auto start = Clock::now();
  int left_images = 0, right_images = 0;
  while (true) {
    if (auto pair = pairer_->PopPair()) {
      if (!first_time_s_) first_time_s_ = std::min(pair->first.time_s, pair->second.time_s);
      StereoFrame frame;
      frame.index = next_index_++;
      char name[32];
      std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(frame.index));
      frame.name = name;
      frame.timestamp_left = pair->first.time_s - *first_time_s_;
      frame.timestamp_right = pair->second.time_s - *first_time_s_;
      frame.left = std::move(pair->first.image);
      frame.right = std::move(pair->second.image);
      if (software) TriggerBoth();  // the next exposure runs while the caller processes this one
      return frame;
    }
    if (SecondsSince(start) > options_.frame_timeout_s) {
      // A side silent for most of the wait has stopped; images still in flight from a camera that
      // just vanished must not hide which one it was.
      const double silent_s = options_.frame_timeout_s / 2.0;
      const bool left_stopped = SecondsSince(last_left_image_) > silent_s;
      const bool right_stopped = SecondsSince(last_right_image_) > silent_s;
      std::ostringstream message;
      message << "no stereo pair for " << options_.frame_timeout_s << " s: ";
      if (left_stopped && right_stopped)
        message << "neither camera delivers images (left " << left_->Describe() << ", right "
                << right_->Describe() << ")";
      else if (left_stopped)
        message << "left camera " << left_->Describe() << " stopped delivering images";
      else if (right_stopped)
        message << "right camera " << right_->Describe() << " stopped delivering images";
      else
        message << "images never matched within " << pairer_->tolerance_s() * 1e3
                << " ms (left " << left_images << ", right " << right_images
                << " images; are both cameras on the same trigger?)";
      if (left_stopped) left_->MarkLost();
      if (right_stopped) right_->MarkLost();
      throw SourceError(message.str());
    }
    if (software && SecondsSince(last_trigger_) > retrigger_s) TriggerBoth();
    // Wait briefly on a side with nothing queued, only drain a side that has: both streams keep
    // flowing, and the pairer drops what cannot pair.
    if (Pull(*left_, true, pairer_->left_pending() ? 0.0 : 0.02)) ++left_images;
    if (Pull(*right_, false, pairer_->right_pending() ? 0.0 : 0.02)) ++right_images;
  }
}

std::string AravisStereoSource::Describe() const {
  std::ostringstream out;
  out << "Aravis stereo: left " << left_->Describe() << ", right " << right_->Describe()
      << ", paired within " << pairer_->tolerance_s() * 1e3 << " ms";
  return out.str();
}

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
