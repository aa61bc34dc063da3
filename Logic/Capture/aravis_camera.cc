// Aravis 0.8 camera wrapper (API: https://aravisproject.github.io/docs/aravis-0.8/). Pixel format
// codes: GenICam PFNC 2.x; Mono10/12/14 are widened to the top of 16 bits.
#ifdef NIR_HAVE_ARAVIS

#include "Capture/aravis_camera.h"
#include "Capture/frame_id_gap.h"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <atomic>
#include <chrono>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace nir {
namespace {

// Throws SourceError "<what>: <glib message>" and frees the error, if there is one.
void ThrowIfError(GError* error, const std::string& what) {
  if (error == nullptr) return;
  std::string message = what + ": " + (error->message ? error->message : "unknown Aravis error");
  g_error_free(error);
  throw SourceError(message);
}

std::string OrEmpty(const char* text) { return text ? std::string(text) : std::string(); }

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

std::string ListForMessage(const std::vector<AravisDeviceInfo>& cameras) {
  if (cameras.empty()) return "no cameras seen";
  std::ostringstream out;
  out << "cameras seen: ";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (i) out << ", ";
    out << cameras[i].id << " (serial " << cameras[i].serial;
    if (!cameras[i].address.empty() && cameras[i].address != "0.0.0.0")
      out << ", " << cameras[i].address;
    out << ")";
  }
  return out.str();
}

}  // namespace

std::vector<AravisDeviceInfo> ListAravisCameras(bool include_fake_interface) {
  if (include_fake_interface) arv_enable_interface("Fake");
  arv_update_device_list();
  std::vector<AravisDeviceInfo> cameras;
  const unsigned count = arv_get_n_devices();
  for (unsigned i = 0; i < count; ++i) {
    AravisDeviceInfo info;
    info.id = OrEmpty(arv_get_device_id(i));
    info.protocol = OrEmpty(arv_get_device_protocol(i));
    info.vendor = OrEmpty(arv_get_device_vendor(i));
    info.model = OrEmpty(arv_get_device_model(i));
    info.serial = OrEmpty(arv_get_device_serial_nbr(i));
    info.address = OrEmpty(arv_get_device_address(i));
    info.physical_id = OrEmpty(arv_get_device_physical_id(i));
    if (info.protocol == "Fake" && !include_fake_interface) continue;
    cameras.push_back(std::move(info));
  }
  return cameras;
}

std::optional<AravisDeviceInfo> FindAravisCamera(const std::vector<AravisDeviceInfo>& cameras,
                                                 const std::string& query) {
  // Exact device ids win over the other keys, which may coincide across vendors.
  for (const auto& camera : cameras)
    if (camera.id == query) return camera;
  std::vector<AravisDeviceInfo> matches;
  for (const auto& camera : cameras) {
    if (camera.serial == query || (!camera.address.empty() && camera.address == query) ||
        (!camera.physical_id.empty() && camera.physical_id == query))
      matches.push_back(camera);
  }
  if (matches.size() > 1)
    throw SourceError("camera '" + query + "' is ambiguous: " + ListForMessage(matches));
  if (matches.empty()) return std::nullopt;
  return matches.front();
}

std::optional<std::uint32_t> ReadGvcpRegister(const std::string& address, std::uint32_t reg,
                                              double timeout_s) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3956);
  if (inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1) return std::nullopt;
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return std::nullopt;
  std::optional<std::uint32_t> value;
  // Connected, so that an ICMP "port unreachable" (no camera process) fails the read at once.
  if (connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 0) {
    static std::atomic<std::uint16_t> next_id{0x4000};
    const std::uint16_t id = next_id++;
    // GVCP command header: key 0x42, flags (0x01: acknowledge), command, payload length, request id.
    const unsigned char command[12] = {0x42, 0x01, 0x00, 0x80, 0x00, 0x04,
                                       static_cast<unsigned char>(id >> 8), static_cast<unsigned char>(id),
                                       static_cast<unsigned char>(reg >> 24), static_cast<unsigned char>(reg >> 16),
                                       static_cast<unsigned char>(reg >> 8), static_cast<unsigned char>(reg)};
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    if (send(fd, command, sizeof command, 0) == sizeof command) {
      while (!value) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now()).count();
        if (left <= 0) break;
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, int(left)) <= 0) break;
        unsigned char ack[64];
        const ssize_t n = recv(fd, ack, sizeof ack, 0);
        if (n < 0) break;  // refused: nothing listens there
        // Acknowledge header: status, 0x0081 READREG_ACK, length, ack id; then the value.
        if (n >= 12 && ack[0] == 0 && ack[1] == 0 && ack[2] == 0x00 && ack[3] == 0x81 &&
            ((ack[6] << 8) | ack[7]) == id)
          value = (std::uint32_t(ack[8]) << 24) | (std::uint32_t(ack[9]) << 16) |
                  (std::uint32_t(ack[10]) << 8) | std::uint32_t(ack[11]);
      }
    }
  }
  close(fd);
  return value;
}

std::string PixelFormatName(std::uint32_t format) {
  switch (format) {
    case ARV_PIXEL_FORMAT_MONO_8: return "Mono8";
    case ARV_PIXEL_FORMAT_MONO_10: return "Mono10";
    case ARV_PIXEL_FORMAT_MONO_12: return "Mono12";
    case ARV_PIXEL_FORMAT_MONO_14: return "Mono14";
    case ARV_PIXEL_FORMAT_MONO_16: return "Mono16";
    case ARV_PIXEL_FORMAT_MONO_10_PACKED: return "Mono10Packed";
    case ARV_PIXEL_FORMAT_MONO_12_PACKED: return "Mono12Packed";
    case ARV_PIXEL_FORMAT_RGB_8_PACKED: return "RGB8";
    case ARV_PIXEL_FORMAT_BAYER_BG_8: return "BayerBG8";
    case ARV_PIXEL_FORMAT_BAYER_GB_8: return "BayerGB8";
    case ARV_PIXEL_FORMAT_BAYER_GR_8: return "BayerGR8";
    case ARV_PIXEL_FORMAT_BAYER_RG_8: return "BayerRG8";
    default: break;
  }
  std::ostringstream out;
  out << "0x" << std::hex << format;
  return out.str();
}

cv::Mat MonoBufferToMat(const void* data, std::size_t size, int width, int height,
                        std::uint32_t format) {
  int significant_bits = 0;
  switch (format) {
    case ARV_PIXEL_FORMAT_MONO_8: significant_bits = 8; break;
    case ARV_PIXEL_FORMAT_MONO_10: significant_bits = 10; break;
    case ARV_PIXEL_FORMAT_MONO_12: significant_bits = 12; break;
    case ARV_PIXEL_FORMAT_MONO_14: significant_bits = 14; break;
    case ARV_PIXEL_FORMAT_MONO_16: significant_bits = 16; break;
    default:
      throw SourceError("pixel format " + PixelFormatName(format) +
                        " is not supported (Mono8, Mono10, Mono12, Mono14 or Mono16)");
  }
  if (width <= 0 || height <= 0)
    throw SourceError("image size " + std::to_string(width) + "x" + std::to_string(height) +
                      " is not positive");
  const std::size_t bytes_per_pixel = significant_bits == 8 ? 1 : 2;
  const std::size_t needed = bytes_per_pixel * std::size_t(width) * std::size_t(height);
  if (data == nullptr || size < needed)
    throw SourceError("buffer of " + std::to_string(size) + " bytes is too small for " +
                      std::to_string(width) + "x" + std::to_string(height) + " " +
                      PixelFormatName(format) + " (" + std::to_string(needed) + " bytes)");
  if (bytes_per_pixel == 1) {
    cv::Mat view(height, width, CV_8UC1, const_cast<void*>(data));
    return view.clone();
  }
  cv::Mat image(height, width, CV_16UC1);
  // PFNC unpacked formats are little endian, as is every host this runs on; copy bytewise to avoid
  // unaligned 16-bit reads from the network buffer.
  std::memcpy(image.data, data, needed);
  const int shift = 16 - significant_bits;
  if (shift > 0) {
    const std::uint16_t mask = std::uint16_t((1u << significant_bits) - 1u);
    image.forEach<std::uint16_t>([&](std::uint16_t& value, const int*) {
      value = std::uint16_t((value & mask) << shift);
    });
  }
  return image;
}

struct AravisCamera::Impl {
  AravisDeviceInfo info;
  AravisCameraOptions options;
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  gulong control_lost_handler = 0;
  std::atomic<bool> lost{false};
  bool acquiring = false;
  std::atomic<std::uint64_t> incomplete{0}, missing{0};
  std::optional<std::uint64_t> last_frame_id;
  int width = 0, height = 0;
  std::uint32_t pixel_format = 0;
  double frame_rate = 0.0, exposure = 0.0, gain = 0.0;
  std::vector<std::string> settings, warnings;

  static void OnControlLost(ArvDevice*, gpointer self) {
    static_cast<Impl*>(self)->lost.store(true);
  }

  std::string Name() const { return info.serial.empty() ? info.id : info.serial; }

  // The constructor's steps, in order (defined below, beside the helpers they use); `who` names the
  // camera in messages. Each throws SourceError on a refusal.
  void Open(const std::string& query, bool gige);
  void Configure(const std::string& who);
  void ConfigureTrigger(const std::string& who);
  void ReadBackFormat(const std::string& who);
  void CreateStream(const std::string& who);
  // A throwing constructor runs no destructor: releases what was opened.
  void ReleaseAfterRefusal();

  // Frame ids between the last one seen and `id` that never came (frame_id_gap.h).
  void CountGap(std::uint64_t id) {
    const FrameIdStep step = StepFrameId(last_frame_id, id);
    missing += step.missing;
    if (step.newer) last_frame_id = id;
  }
};

namespace {

// What the camera had before we wrote to it, restored when a later setting is refused.
struct SavedSettings {
  std::string pixel_format;
  std::optional<double> exposure, gain, frame_rate;
  std::optional<std::string> trigger_mode, trigger_source;
};

std::optional<double> ReadDouble(ArvCamera* camera, const char* feature) {
  GError* error = nullptr;
  if (!arv_camera_is_feature_available(camera, feature, &error)) {
    g_clear_error(&error);
    return std::nullopt;
  }
  const double value = arv_camera_get_float(camera, feature, &error);
  if (error) {
    g_clear_error(&error);
    return std::nullopt;
  }
  return value;
}

std::optional<std::string> ReadString(ArvCamera* camera, const char* feature) {
  GError* error = nullptr;
  if (!arv_camera_is_feature_available(camera, feature, &error)) {
    g_clear_error(&error);
    return std::nullopt;
  }
  const char* value = arv_camera_get_string(camera, feature, &error);
  if (error || value == nullptr) {
    g_clear_error(&error);
    return std::nullopt;
  }
  return std::string(value);
}

SavedSettings Save(ArvCamera* camera) {
  SavedSettings saved;
  GError* error = nullptr;
  saved.pixel_format = OrEmpty(arv_camera_get_pixel_format_as_string(camera, &error));
  g_clear_error(&error);
  saved.exposure = ReadDouble(camera, "ExposureTime");
  if (!saved.exposure) saved.exposure = ReadDouble(camera, "ExposureTimeAbs");
  saved.gain = ReadDouble(camera, "Gain");
  saved.frame_rate = ReadDouble(camera, "AcquisitionFrameRate");
  saved.trigger_mode = ReadString(camera, "TriggerMode");
  saved.trigger_source = ReadString(camera, "TriggerSource");
  return saved;
}

// Best effort: each feature on its own, errors ignored (the camera may be why we are restoring).
void Restore(ArvCamera* camera, const SavedSettings& saved) {
  GError* error = nullptr;
  if (!saved.pixel_format.empty()) {
    arv_camera_set_pixel_format_from_string(camera, saved.pixel_format.c_str(), &error);
    g_clear_error(&error);
  }
  if (saved.exposure) arv_camera_set_exposure_time(camera, *saved.exposure, &error), g_clear_error(&error);
  if (saved.gain) arv_camera_set_gain(camera, *saved.gain, &error), g_clear_error(&error);
  if (saved.frame_rate) arv_camera_set_frame_rate(camera, *saved.frame_rate, &error), g_clear_error(&error);
  if (saved.trigger_source)
    arv_camera_set_string(camera, "TriggerSource", saved.trigger_source->c_str(), &error), g_clear_error(&error);
  if (saved.trigger_mode)
    arv_camera_set_string(camera, "TriggerMode", saved.trigger_mode->c_str(), &error), g_clear_error(&error);
}

// Writes `asked` within the camera's bounds, reads back what it took and reports both.
double WriteFloat(ArvCamera* camera, const std::string& who, const char* name, const char* unit,
                  double asked, void (*set)(ArvCamera*, double, GError**),
                  double (*get)(ArvCamera*, GError**),
                  void (*bounds)(ArvCamera*, double*, double*, GError**), std::vector<std::string>& settings,
                  std::vector<std::string>& warnings) {
  GError* error = nullptr;
  double lo = 0.0, hi = 0.0;
  bounds(camera, &lo, &hi, &error);
  double value = asked;
  if (error) {
    g_clear_error(&error);
  } else if (hi > lo) {
    value = std::clamp(asked, lo, hi);
  }
  set(camera, value, &error);
  ThrowIfError(error, who + ": " + name + " " + fmt::format("{:g}", asked));
  const double taken = get(camera, &error);
  ThrowIfError(error, who + ": reading back " + name);
  std::string line = fmt::format("{} {:g} {}", name, taken, unit);
  if (std::abs(taken - asked) > 1e-6 * std::max(1.0, std::abs(asked))) {
    line += fmt::format(" (asked {:g}: the camera's range is {:g}..{:g} {})", asked, lo, hi, unit);
    warnings.push_back(who + ": " + line);
  }
  settings.push_back(line);
  return taken;
}

// The camera `query` names among those discovered (or `known`); an IP address that discovery missed is
// taken as a GigE camera on another subnet, which answers a direct request.
AravisDeviceInfo ResolveDevice(const std::string& query, const std::vector<AravisDeviceInfo>* known) {
  const bool fake = StartsWith(query, "Fake");
  if (fake) arv_enable_interface("Fake");
  std::vector<AravisDeviceInfo> discovered;
  if (!known) discovered = ListAravisCameras(fake);
  const auto& cameras = known ? *known : discovered;
  auto found = FindAravisCamera(cameras, query);
  if (found) return *found;
  GInetAddress* address = g_inet_address_new_from_string(query.c_str());
  if (address == nullptr)
    throw SourceError("no Aravis camera '" + query + "' (" + ListForMessage(cameras) + ")");
  g_object_unref(address);
  return AravisDeviceInfo{query, "GigEVision", "", "", "", query, ""};
}

// Refuses a GigE camera another program controls before opening it: Aravis would otherwise retry its
// control request for seconds and end in a register timeout.
void RefuseIfInUse(const AravisDeviceInfo& info, const std::string& query) {
  const auto ccp = ReadGvcpRegister(info.address, kGvcpControlChannelPrivilege, 0.5);
  if (!ccp)
    throw SourceError("camera '" + query + "' (" + info.address + ") does not answer");
  if (*ccp != 0)
    throw SourceError("camera '" + query + "' (" + info.id + ", " + info.address +
                      ") is in use by another program (control access denied)");
}

}  // namespace

void AravisCamera::Impl::Open(const std::string& query, bool gige) {
  GError* error = nullptr;
  // Open GigE cameras by address: no second discovery round (about a second each).
  camera = arv_camera_new(gige ? info.address.c_str() : info.id.c_str(), &error);
  ThrowIfError(error, "cannot open camera '" + query + "'");
  if (camera == nullptr) throw SourceError("cannot open camera '" + query + "'");
  if (arv_camera_is_gv_device(camera) && !arv_gv_device_is_controller(ARV_GV_DEVICE(arv_camera_get_device(camera)))) {
    g_object_unref(camera);
    throw SourceError("camera '" + query + "' is in use by another program (control access denied)");
  }
  if (info.serial.empty()) info.serial = OrEmpty(arv_camera_get_device_serial_number(camera, nullptr));
  if (info.model.empty()) info.model = OrEmpty(arv_camera_get_model_name(camera, nullptr));
  if (info.vendor.empty()) info.vendor = OrEmpty(arv_camera_get_vendor_name(camera, nullptr));
}

void AravisCamera::Impl::Configure(const std::string& who) {
  GError* error = nullptr;
  arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
  ThrowIfError(error, who + ": AcquisitionMode Continuous");
  if (!options.pixel_format.empty()) {
    arv_camera_set_pixel_format_from_string(camera, options.pixel_format.c_str(), &error);
    ThrowIfError(error, who + ": PixelFormat " + options.pixel_format);
  }
  if (options.region) {
    const cv::Rect& r = *options.region;
    arv_camera_set_region(camera, r.x, r.y, r.width, r.height, &error);
    ThrowIfError(error, who + ": region");
  }
  if (options.exposure_us)
    exposure = WriteFloat(camera, who, "ExposureTime", "us", *options.exposure_us, &arv_camera_set_exposure_time,
                          &arv_camera_get_exposure_time, &arv_camera_get_exposure_time_bounds, settings, warnings);
  if (options.gain)
    gain = WriteFloat(camera, who, "Gain", "", *options.gain, &arv_camera_set_gain, &arv_camera_get_gain,
                      &arv_camera_get_gain_bounds, settings, warnings);
  ConfigureTrigger(who);
}

void AravisCamera::Impl::ConfigureTrigger(const std::string& who) {
  GError* error = nullptr;
  switch (options.trigger) {
    case TriggerMode::kFreeRun:
      arv_camera_clear_triggers(camera, &error);
      ThrowIfError(error, who + ": clearing triggers");
      if (options.frame_rate_hz)
        WriteFloat(camera, who, "AcquisitionFrameRate", "Hz", *options.frame_rate_hz, &arv_camera_set_frame_rate,
                   &arv_camera_get_frame_rate, &arv_camera_get_frame_rate_bounds, settings, warnings);
      break;
    case TriggerMode::kSoftware:
      arv_camera_set_trigger(camera, "Software", &error);
      ThrowIfError(error, who + ": software trigger");
      settings.push_back("TriggerSource Software");
      break;
    case TriggerMode::kHardware:
      arv_camera_set_trigger(camera, options.hardware_trigger_source.c_str(), &error);
      ThrowIfError(error, who + ": hardware trigger on " + options.hardware_trigger_source);
      settings.push_back("TriggerSource " + options.hardware_trigger_source);
      break;
  }
}

// What the camera took: region, pixel format (a mono one, or refused now rather than on the first
// frame), frame rate, exposure and gain.
void AravisCamera::Impl::ReadBackFormat(const std::string& who) {
  GError* error = nullptr;
  gint x = 0, y = 0;
  arv_camera_get_region(camera, &x, &y, &width, &height, &error);
  ThrowIfError(error, who + ": reading the region");
  pixel_format = arv_camera_get_pixel_format(camera, &error);
  ThrowIfError(error, who + ": reading PixelFormat");
  if (!options.pixel_format.empty() && PixelFormatName(pixel_format) != options.pixel_format)
    throw SourceError(who + ": PixelFormat " + options.pixel_format + " not taken (the camera has " +
                      PixelFormatName(pixel_format) + ")");
  // Reject colour and packed formats now rather than on the first frame.
  std::vector<unsigned char> probe(2, 0);
  try {
    MonoBufferToMat(probe.data(), probe.size(), 1, 1, pixel_format);
  } catch (const SourceError& e) {
    throw SourceError(who + ": " + e.what());
  }
  settings.insert(settings.begin(), fmt::format("PixelFormat {} {}x{}", PixelFormatName(pixel_format), width, height));
  frame_rate = arv_camera_get_frame_rate(camera, &error);
  if (error) {  // optional feature
    g_clear_error(&error);
    frame_rate = 0.0;
  }
  if (!exposure) exposure = ReadDouble(camera, "ExposureTime").value_or(0.0);
  if (!gain) gain = ReadDouble(camera, "Gain").value_or(0.0);
}

void AravisCamera::Impl::CreateStream(const std::string& who) {
  GError* error = nullptr;
  stream = arv_camera_create_stream(camera, nullptr, nullptr, &error);
  ThrowIfError(error, who + ": creating the stream");
  if (stream == nullptr) throw SourceError(who + ": cannot create a stream");
  if (arv_camera_is_gv_device(camera)) {
    // Negotiated when the stream was created; what lost packets are counted in.
    const guint packet = arv_camera_gv_get_packet_size(camera, &error);
    if (error) g_clear_error(&error);
    else settings.push_back(fmt::format("GevSCPSPacketSize {} bytes", packet));
  }
  const guint payload = arv_camera_get_payload(camera, &error);
  ThrowIfError(error, who + ": reading PayloadSize");
  for (int i = 0; i < std::max(2, options.stream_buffers); ++i)
    arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));
}

void AravisCamera::Impl::ReleaseAfterRefusal() {
  if (stream) g_object_unref(stream);
  if (control_lost_handler) g_signal_handler_disconnect(arv_camera_get_device(camera), control_lost_handler);
  g_object_unref(camera);
}

AravisCamera::AravisCamera(const std::string& query, const AravisCameraOptions& options,
                           const std::vector<AravisDeviceInfo>* known)
    : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.options = options;
  d.info = ResolveDevice(query, known);
  const bool gige = d.info.protocol == "GigEVision" && !d.info.address.empty();
  if (gige && options.refuse_if_in_use) RefuseIfInUse(d.info, query);
  d.Open(query, gige);
  const std::string who = "camera " + d.Name();
  const SavedSettings saved = Save(d.camera);
  try {
    d.control_lost_handler = g_signal_connect(arv_camera_get_device(d.camera), "control-lost",
                                              G_CALLBACK(&Impl::OnControlLost), &d);
    d.Configure(who);
    d.ReadBackFormat(who);
    d.CreateStream(who);
  } catch (const SourceError&) {
    // A refused request must not stay in the camera: put back what it had.
    if (!d.lost.load()) Restore(d.camera, saved);
    d.ReleaseAfterRefusal();
    throw;
  }
}

AravisCamera::~AravisCamera() {
  Impl& d = *impl_;
  if (d.camera && d.control_lost_handler)
    g_signal_handler_disconnect(arv_camera_get_device(d.camera), d.control_lost_handler);
  if (!d.lost.load()) {
    if (d.acquiring) arv_camera_stop_acquisition(d.camera, nullptr);
    if (d.stream) g_object_unref(d.stream);
    if (d.camera) g_object_unref(d.camera);
    return;
  }
  // Closing a GigE camera that no longer answers waits out GVCP retries (about 10 s in Aravis 0.8):
  // release it in the background so that the caller (pipeline, GUI) is not blocked.
  ArvStream* stream = d.stream;
  ArvCamera* camera = d.camera;
  std::thread([stream, camera] {
    if (stream) g_object_unref(stream);
    if (camera) g_object_unref(camera);
  }).detach();
}

void AravisCamera::StartAcquisition() {
  GError* error = nullptr;
  arv_camera_start_acquisition(impl_->camera, &error);
  ThrowIfError(error, "camera " + impl_->Name() + ": starting acquisition");
  impl_->acquiring = true;
}

void AravisCamera::StopAcquisition() {
  if (!impl_->acquiring) return;
  impl_->acquiring = false;
  if (impl_->lost.load()) return;
  GError* error = nullptr;
  arv_camera_stop_acquisition(impl_->camera, &error);
  ThrowIfError(error, "camera " + impl_->Name() + ": stopping acquisition");
}

void AravisCamera::SoftwareTrigger() {
  if (impl_->lost.load()) throw SourceError("camera " + impl_->Name() + " lost (control connection)");
  GError* error = nullptr;
  arv_camera_software_trigger(impl_->camera, &error);
  ThrowIfError(error, "camera " + impl_->Name() + ": software trigger");
}

std::optional<CameraImage> AravisCamera::Pop(double timeout_s) {
  Impl& d = *impl_;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(std::max(0.0, timeout_s));
  while (true) {
    if (d.lost.load())
      throw SourceError("camera " + d.Name() + " (" + d.info.id +
                        ") lost: it stopped answering");
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(
        deadline - std::chrono::steady_clock::now());
    // Short slices so that a lost camera is noticed promptly; a zero timeout only drains.
    ArvBuffer* buffer =
        left.count() > 0
            ? arv_stream_timeout_pop_buffer(d.stream, std::min<guint64>(guint64(left.count()), 100000))
            : arv_stream_try_pop_buffer(d.stream);
    if (buffer == nullptr) {
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      continue;
    }
    d.CountGap(arv_buffer_get_frame_id(buffer));
    if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) {
      ++d.incomplete;
      arv_stream_push_buffer(d.stream, buffer);
      continue;
    }
    CameraImage out;
    try {
      std::size_t size = 0;
      const void* data = arv_buffer_get_data(buffer, &size);
      out.image = MonoBufferToMat(data, size, arv_buffer_get_image_width(buffer),
                                  arv_buffer_get_image_height(buffer),
                                  arv_buffer_get_image_pixel_format(buffer));
    } catch (const SourceError& e) {
      arv_stream_push_buffer(d.stream, buffer);
      throw SourceError("camera " + d.Name() + ": " + e.what());
    }
    out.host_time_s = 1e-9 * double(arv_buffer_get_system_timestamp(buffer));
    out.device_timestamp_ns = arv_buffer_get_timestamp(buffer);
    out.frame_id = arv_buffer_get_frame_id(buffer);
    arv_stream_push_buffer(d.stream, buffer);
    return out;
  }
}

const AravisDeviceInfo& AravisCamera::info() const { return impl_->info; }
std::string AravisCamera::pixel_format() const { return PixelFormatName(impl_->pixel_format); }
int AravisCamera::width() const { return impl_->width; }
int AravisCamera::height() const { return impl_->height; }
double AravisCamera::frame_rate_hz() const { return impl_->frame_rate; }
bool AravisCamera::lost() const { return impl_->lost.load(); }
void AravisCamera::MarkLost() { impl_->lost.store(true); }
std::uint64_t AravisCamera::incomplete_buffers() const { return impl_->incomplete; }
CameraLosses AravisCamera::losses() const { return {impl_->incomplete.load(), impl_->missing.load()}; }
double AravisCamera::exposure_us() const { return impl_->exposure; }
double AravisCamera::gain() const { return impl_->gain; }
const std::vector<std::string>& AravisCamera::settings() const { return impl_->settings; }
const std::vector<std::string>& AravisCamera::warnings() const { return impl_->warnings; }

std::string AravisCamera::Describe() const {
  const Impl& d = *impl_;
  std::ostringstream out;
  out << d.Name() << " (" << d.info.vendor << " " << d.info.model << ", " << d.info.protocol;
  if (!d.info.address.empty() && d.info.address != "0.0.0.0") out << " " << d.info.address;
  out << ") " << pixel_format() << " " << d.width << "x" << d.height << " "
      << ToString(d.options.trigger);
  return out.str();
}

}  // namespace nir

#endif  // NIR_HAVE_ARAVIS
