// Image sensor model of the simulated cameras: photo-electrons -> digital numbers (DN), with photon shot
// noise (Poisson, in its Gaussian limit), read noise, black level, full-well saturation and ADC bit depth.
// EMVA Standard 1288 (release 4.0), "Standard for characterization of image sensors and cameras", sec. 2:
// mean DN = black + K * electrons, variance = K^2 (electrons + read^2) + quantization. Parameters and
// defaults are documented in docs/simulation.md.
//
// Speed: the background (dark NIR with a gentle gradient) is exposed for the whole frame from a bank of
// precomputed standard-normal samples, each row starting at a random offset in the bank; only the patches
// that carry scene signal (markers, glints, boards) are exposed pixel by pixel.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace nir {

struct SensorParameters {
  double full_well_e = 10000.0;        // electrons at saturation
  int bit_depth = 8;                   // ADC bits: 8 -> CV_8U; 10, 12, 16 -> CV_16U (values 0..2^bits-1)
  double gain_e_per_dn = 0.0;          // electrons per DN; 0 = full_well_e / (2^bit_depth - 1)
  double read_noise_e = 12.0;          // RMS electrons
  double black_level_dn = 2.0;         // DN offset of a dark pixel
  double background_e = 160.0;         // ambient NIR background, electrons, at the frame centre
  double background_gradient = 0.5;    // relative change of the background across the frame (0..2)
  double background_gradient_angle_deg = 30.0;  // direction of the gradient in the image
  // Exposure: peak signal of a marker facing the camera at reference_distance_mm, as a fraction of the
  // full well (before the PSF). Retro-reflected irradiance falls off as 1/distance^2.
  double marker_peak_fraction = 0.7;
  double reference_distance_mm = 1500.0;
  bool noise = true;                   // shot and read noise on/off (off: exact, still quantized)

  double gain() const;                 // effective e-/DN
  int max_dn() const { return (1 << bit_depth) - 1; }
  int output_type() const { return bit_depth <= 8 ? CV_8UC1 : CV_16UC1; }
  // Peak electrons of a marker at `distance_mm` from the camera (illuminators beside the lens).
  double MarkerPeakElectrons(double distance_mm) const;
};

// Throws std::invalid_argument naming the key (prefixed by `where`, e.g. "sensor.read_noise_e").
SensorParameters ParseSensorParameters(const nlohmann::json& json, const std::string& where = "sensor");
nlohmann::json SensorParametersToJson(const SensorParameters& parameters);
void ValidateSensorParameters(const SensorParameters& parameters, const std::string& where = "sensor");

// A patch of scene signal, electrons (CV_32FC1), whose top-left pixel is `rect.tl()`.
struct SignalPatch {
  cv::Rect rect;
  cv::Mat electrons;
};

// One camera's sensor. Exposing is deterministic in (parameters, noise_seed); immutable after
// construction, so it may be shared between threads.
class SensorModel {
 public:
  SensorModel(const SensorParameters& parameters, int width, int height);

  const SensorParameters& parameters() const { return parameters_; }
  int width() const { return width_; }
  int height() const { return height_; }

  // Mean background electrons at pixel (u, v).
  double BackgroundElectrons(int u, int v) const;
  // Background everywhere plus the patches' signal (patches must not overlap; clipped to the image).
  cv::Mat Expose(const std::vector<SignalPatch>& patches, std::uint64_t noise_seed) const;
  // Whole-frame signal image (CV_32FC1, width x height) in electrons, background added here.
  cv::Mat ExposeFull(const cv::Mat& signal_electrons, std::uint64_t noise_seed) const;

 private:
  SensorParameters parameters_;
  int width_, height_;
  double gain_;
  // Background electrons = a + bu * u + bv * v.
  double background_a_, background_bu_, background_bv_;
};

// Process-wide bank of standard-normal samples (fixed seed, 2^20 floats).
const std::vector<float>& StandardNormalBank();

// SplitMix64 (Steele, Lea & Flood 2014): a small, fast, well-mixed generator for seeds and offsets.
inline std::uint64_t SplitMix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
// Combines seeds into one (order matters).
std::uint64_t MixSeed(std::uint64_t a, std::uint64_t b);

}  // namespace nir
