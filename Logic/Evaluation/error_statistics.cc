// Error summaries (see error_statistics.h).
#include "Evaluation/error_statistics.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace nir {

ErrorStatistics ComputeErrorStatistics(const std::vector<double>& errors) {
  ErrorStatistics s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  double sum_sq = 0.0, sum_abs = 0.0, sum = 0.0;
  for (double e : errors) {
    sum_sq += e * e;
    sum_abs += std::abs(e);
    sum += e;
    s.max_abs = std::max(s.max_abs, std::abs(e));
  }
  s.rmse = std::sqrt(sum_sq / s.count);
  s.mae = sum_abs / s.count;
  s.mean = sum / s.count;
  return s;
}

nlohmann::json ToJson(const ErrorStatistics& s) {
  return {{"count", s.count}, {"rmse_mm", s.rmse}, {"mae_mm", s.mae}, {"max_abs_mm", s.max_abs},
          {"mean_signed_mm", s.mean}};
}

double RmsAboutMean(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double mean = 0.0;
  for (double v : values) mean += v;
  mean /= values.size();
  double sum_sq = 0.0;
  for (double v : values) sum_sq += (v - mean) * (v - mean);
  return std::sqrt(sum_sq / values.size());
}

}  // namespace nir
