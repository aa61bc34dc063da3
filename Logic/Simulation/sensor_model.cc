// Sensor model after EMVA 1288 (see sensor_model.h); Gaussian approximation of Poisson shot noise, which
// is accurate to well under a DN for the tens of electrons and more that reach a pixel here.
#include "Simulation/sensor_model.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace nir {
namespace {

constexpr std::size_t kBankSize = std::size_t{1} << 20;

template <typename T>
void ExposeRowBackground(T* row, int width, double mean0, double mean_step, double sigma_dn,
                         const float* noise, int max_dn) {
  const float m0 = static_cast<float>(mean0), step = static_cast<float>(mean_step);
  const float s = static_cast<float>(sigma_dn), hi = static_cast<float>(max_dn);
  for (int u = 0; u < width; ++u) {
    float v = m0 + step * static_cast<float>(u) + s * noise[u] + 0.5f;
    v = std::min(std::max(v, 0.0f), hi + 0.49f);
    row[u] = static_cast<T>(static_cast<int>(v));
  }
}

template <typename T>
cv::Mat ExposeImpl(const SensorModel& sensor, double gain, const std::vector<SignalPatch>& patches,
                   std::uint64_t noise_seed) {
  const SensorParameters& p = sensor.parameters();
  const int width = sensor.width(), height = sensor.height();
  cv::Mat image(height, width, p.output_type());
  const std::vector<float>& bank = StandardNormalBank();
  std::uint64_t state = MixSeed(noise_seed, 0x5E1150Full);
  const int max_dn = p.max_dn();
  const double read_dn = p.read_noise_e / gain;
  const std::vector<float> zeros(width, 0.0f);
  for (int v = 0; v < height; ++v) {
    // Background shot noise is evaluated at the row's centre: the gradient is gentle.
    const double mean_e0 = sensor.BackgroundElectrons(0, v);
    const double mean_e_mid = sensor.BackgroundElectrons(width / 2, v);
    const double step_e = width > 1 ? (sensor.BackgroundElectrons(width - 1, v) - mean_e0) / (width - 1) : 0.0;
    const double sigma_dn = p.noise ? std::sqrt(std::max(mean_e_mid, 0.0) + p.read_noise_e * p.read_noise_e) / gain : 0.0;
    const std::size_t offset = SplitMix64(state) % (kBankSize - width);
    ExposeRowBackground(image.ptr<T>(v), width, p.black_level_dn + mean_e0 / gain, step_e / gain, sigma_dn,
                        p.noise ? bank.data() + offset : zeros.data(), max_dn);
  }
  for (const SignalPatch& patch : patches) {
    const cv::Rect clipped = patch.rect & cv::Rect(0, 0, width, height);
    if (clipped.empty()) continue;
    if (patch.electrons.type() != CV_32FC1 || patch.electrons.size() != patch.rect.size())
      throw std::invalid_argument("signal patch must be CV_32FC1 of the rect's size");
    std::uint64_t patch_state = MixSeed(noise_seed, (static_cast<std::uint64_t>(clipped.x) << 32) ^ clipped.y);
    for (int v = clipped.y; v < clipped.y + clipped.height; ++v) {
      const float* signal = patch.electrons.ptr<float>(v - patch.rect.y) - patch.rect.x;
      T* out = image.ptr<T>(v);
      for (int u = clipped.x; u < clipped.x + clipped.width; ++u) {
        double electrons = sensor.BackgroundElectrons(u, v) + signal[u];
        double dn;
        if (p.noise) {
          const std::uint64_t r = SplitMix64(patch_state);
          const float shot = bank[r & (kBankSize - 1)];
          const float read = bank[(r >> 32) & (kBankSize - 1)];
          electrons += std::sqrt(std::max(electrons, 0.0)) * shot;
          electrons = std::min(std::max(electrons, 0.0), p.full_well_e);
          dn = p.black_level_dn + electrons / gain + read_dn * read;
        } else {
          electrons = std::min(std::max(electrons, 0.0), p.full_well_e);
          dn = p.black_level_dn + electrons / gain;
        }
        out[u] = static_cast<T>(std::clamp(static_cast<int>(std::lround(dn)), 0, max_dn));
      }
    }
  }
  return image;
}

void Check(bool ok, const std::string& where, const char* key, const std::string& what) {
  if (!ok) throw std::invalid_argument(where + "." + key + ": " + what);
}

}  // namespace

double SensorParameters::gain() const {
  return gain_e_per_dn > 0.0 ? gain_e_per_dn : full_well_e / max_dn();
}

double SensorParameters::MarkerPeakElectrons(double distance_mm) const {
  const double ratio = reference_distance_mm / std::max(distance_mm, 1.0);
  return marker_peak_fraction * full_well_e * ratio * ratio;
}

std::uint64_t MixSeed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t state = a * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull;
  SplitMix64(state);
  state ^= b;
  return SplitMix64(state);
}

const std::vector<float>& StandardNormalBank() {
  static const std::vector<float> bank = [] {
    // Box-Muller from SplitMix64: identical on every platform (unlike std::normal_distribution).
    std::vector<float> samples(kBankSize);
    std::uint64_t state = 0x4E4952547261636Bull;  // "NIRTrack"
    for (std::size_t i = 0; i < kBankSize; i += 2) {
      const double u1 = (static_cast<double>(SplitMix64(state) >> 11) + 1.0) * 0x1.0p-53;
      const double u2 = static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53;
      const double radius = std::sqrt(-2.0 * std::log(u1));
      samples[i] = static_cast<float>(radius * std::cos(2.0 * M_PI * u2));
      samples[i + 1] = static_cast<float>(radius * std::sin(2.0 * M_PI * u2));
    }
    return samples;
  }();
  return bank;
}

void ValidateSensorParameters(const SensorParameters& p, const std::string& where) {
  Check(std::isfinite(p.full_well_e) && p.full_well_e > 0, where, "full_well_e", "must be > 0");
  Check(p.bit_depth == 8 || p.bit_depth == 10 || p.bit_depth == 12 || p.bit_depth == 14 || p.bit_depth == 16,
        where, "bit_depth", "must be 8, 10, 12, 14 or 16");
  Check(std::isfinite(p.gain_e_per_dn) && p.gain_e_per_dn >= 0, where, "gain_e_per_dn",
        "must be >= 0 (0: full well / max DN)");
  Check(std::isfinite(p.read_noise_e) && p.read_noise_e >= 0, where, "read_noise_e", "must be >= 0");
  Check(std::isfinite(p.black_level_dn) && p.black_level_dn >= 0, where, "black_level_dn", "must be >= 0");
  Check(std::isfinite(p.background_e) && p.background_e >= 0, where, "background_e", "must be >= 0");
  Check(std::isfinite(p.background_gradient) && p.background_gradient >= 0 && p.background_gradient <= 2,
        where, "background_gradient", "must be in [0, 2]");
  Check(std::isfinite(p.background_gradient_angle_deg), where, "background_gradient_angle_deg",
        "must be finite");
  Check(std::isfinite(p.marker_peak_fraction) && p.marker_peak_fraction > 0, where, "marker_peak_fraction",
        "must be > 0");
  Check(std::isfinite(p.reference_distance_mm) && p.reference_distance_mm > 0, where,
        "reference_distance_mm", "must be > 0");
}

SensorParameters ParseSensorParameters(const nlohmann::json& json, const std::string& where) {
  if (!json.is_object()) throw std::invalid_argument(where + ": expected an object");
  SensorParameters p;
  for (const auto& item : json.items()) {
    // Not a structured binding: lambdas capture those only from C++20 (clang refuses it in C++17).
    const std::string& key = item.key();
    const nlohmann::json& value = item.value();
    auto number = [&](double* target) {
      if (!value.is_number()) throw std::invalid_argument(where + "." + key + ": expected a number");
      *target = value.get<double>();
    };
    if (key == "full_well_e") number(&p.full_well_e);
    else if (key == "bit_depth") {
      if (!value.is_number_integer()) throw std::invalid_argument(where + ".bit_depth: expected an integer");
      p.bit_depth = value.get<int>();
    } else if (key == "gain_e_per_dn") number(&p.gain_e_per_dn);
    else if (key == "read_noise_e") number(&p.read_noise_e);
    else if (key == "black_level_dn") number(&p.black_level_dn);
    else if (key == "background_e") number(&p.background_e);
    else if (key == "background_gradient") number(&p.background_gradient);
    else if (key == "background_gradient_angle_deg") number(&p.background_gradient_angle_deg);
    else if (key == "marker_peak_fraction") number(&p.marker_peak_fraction);
    else if (key == "reference_distance_mm") number(&p.reference_distance_mm);
    else if (key == "noise") {
      if (!value.is_boolean()) throw std::invalid_argument(where + ".noise: expected true or false");
      p.noise = value.get<bool>();
    } else {
      throw std::invalid_argument(where + "." + key + ": unknown key");
    }
  }
  ValidateSensorParameters(p, where);
  return p;
}

nlohmann::json SensorParametersToJson(const SensorParameters& p) {
  return {{"full_well_e", p.full_well_e},
          {"bit_depth", p.bit_depth},
          {"gain_e_per_dn", p.gain_e_per_dn},
          {"read_noise_e", p.read_noise_e},
          {"black_level_dn", p.black_level_dn},
          {"background_e", p.background_e},
          {"background_gradient", p.background_gradient},
          {"background_gradient_angle_deg", p.background_gradient_angle_deg},
          {"marker_peak_fraction", p.marker_peak_fraction},
          {"reference_distance_mm", p.reference_distance_mm},
          {"noise", p.noise}};
}

SensorModel::SensorModel(const SensorParameters& parameters, int width, int height)
    : parameters_(parameters), width_(width), height_(height) {
  ValidateSensorParameters(parameters_);
  if (width <= 0 || height <= 0) throw std::invalid_argument("sensor size must be positive");
  gain_ = parameters_.gain();
  // Linear gradient: +-gradient/2 of the centre level at the ends of the frame's diagonal extent.
  const double angle = parameters_.background_gradient_angle_deg * M_PI / 180.0;
  const double half_extent = 0.5 * (std::abs(std::cos(angle)) * width + std::abs(std::sin(angle)) * height);
  const double slope = parameters_.background_e * 0.5 * parameters_.background_gradient / half_extent;
  background_bu_ = slope * std::cos(angle);
  background_bv_ = slope * std::sin(angle);
  background_a_ = parameters_.background_e - background_bu_ * 0.5 * (width - 1) - background_bv_ * 0.5 * (height - 1);
}

double SensorModel::BackgroundElectrons(int u, int v) const {
  return std::max(0.0, background_a_ + background_bu_ * u + background_bv_ * v);
}

cv::Mat SensorModel::Expose(const std::vector<SignalPatch>& patches, std::uint64_t noise_seed) const {
  if (parameters_.output_type() == CV_8UC1) return ExposeImpl<std::uint8_t>(*this, gain_, patches, noise_seed);
  return ExposeImpl<std::uint16_t>(*this, gain_, patches, noise_seed);
}

cv::Mat SensorModel::ExposeFull(const cv::Mat& signal_electrons, std::uint64_t noise_seed) const {
  if (signal_electrons.type() != CV_32FC1 || signal_electrons.cols != width_ || signal_electrons.rows != height_)
    throw std::invalid_argument("ExposeFull: signal must be CV_32FC1 of " + std::to_string(width_) + "x" +
                                std::to_string(height_));
  return Expose({SignalPatch{cv::Rect(0, 0, width_, height_), signal_electrons}}, noise_seed);
}

}  // namespace nir
