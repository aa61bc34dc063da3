// Summary statistics of signed errors (measured - true): RMSE, MAE, the true maximum |error| and the
// mean signed error (what the paper's Table 6 "max error" column most likely holds: it is below the RMSE for D16 and D14).
#pragma once

#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace nir {

struct ErrorStatistics {
  int count = 0;
  double rmse = 0.0;
  double mae = 0.0;
  double max_abs = 0.0;
  double mean = 0.0;  // signed
};

ErrorStatistics ComputeErrorStatistics(const std::vector<double>& errors);
nlohmann::json ToJson(const ErrorStatistics& statistics);

// Root mean square of the deviations from the mean (population form): the paper's per-axis stability.
double RmsAboutMean(const std::vector<double>& values);

}  // namespace nir
