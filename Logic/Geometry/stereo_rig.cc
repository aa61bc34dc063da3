// Stereo rig file I/O and validation. Format: docs/interfaces.md (OpenCV FileStorage YAML, or JSON with
// the same keys). Nearest rotation by SVD: Higham, "Matrix nearness problems", 1989.
#include "Geometry/stereo_rig.h"

#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <fstream>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>
#include <thread>

#include "Geometry/triangulation.h"


namespace nir {

RigFileError::RigFileError(const std::string& file, const std::string& key, const std::string& what)
    : std::runtime_error(file + (key.empty() ? "" : ": key '" + key + "'") + ": " + what),
      file_(file), key_(key) {}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Eigen::Matrix3d StereoRig::essential() const { return EssentialMatrix(right_from_left); }

double StereoRig::epipolar_tolerance_px(double floor_px) const {
  // A matched pair's epipolar distance combines both centres' errors and the calibration's: 4 sigma of
  // the calibration's reprojection RMS (each view) covers it with margin.
  const double from_calibration = rms_reprojection_px ? 4.0 * std::sqrt(2.0) * *rms_reprojection_px : 0.0;
  return std::max(floor_px, from_calibration);
}

namespace {

// Reads a matrix node: an OpenCV matrix, a {rows, cols, data} map, a flat sequence, or a sequence of rows.
Eigen::MatrixXd ReadMatrix(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (node.empty() || node.isNone()) throw RigFileError(file, key, "missing");
  Eigen::MatrixXd out;
  if (node.isMap()) {
    cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
    if (rows.empty() || cols.empty() || data.empty() || !data.isSeq()) {
      throw RigFileError(file, key, "expected a matrix (rows, cols, data)");
    }
    const int r = static_cast<int>(rows), c = static_cast<int>(cols);
    const long long count = static_cast<long long>(r) * c;  // int rows x cols can overflow (fuzz_rig_yaml)
    if (r <= 0 || c <= 0 || static_cast<long long>(data.size()) != count) {
      throw RigFileError(file, key, "matrix data has " + std::to_string(data.size()) +
                                        " values, rows x cols = " + std::to_string(count));
    }
    out.resize(r, c);
    for (int i = 0; i < r * c; ++i) {
      if (!data[i].isReal() && !data[i].isInt()) throw RigFileError(file, key, "non-numeric value");
      out(i / c, i % c) = static_cast<double>(data[i]);
    }
  } else if (node.isSeq()) {
    const int n = static_cast<int>(node.size());
    if (n == 0) throw RigFileError(file, key, "empty");
    if (node[0].isSeq()) {
      const int c = static_cast<int>(node[0].size());
      out.resize(n, c);
      for (int i = 0; i < n; ++i) {
        if (!node[i].isSeq() || static_cast<int>(node[i].size()) != c) {
          throw RigFileError(file, key, "rows of different lengths");
        }
        for (int j = 0; j < c; ++j) {
          if (!node[i][j].isReal() && !node[i][j].isInt()) throw RigFileError(file, key, "non-numeric value");
          out(i, j) = static_cast<double>(node[i][j]);
        }
      }
    } else {
      out.resize(1, n);
      for (int i = 0; i < n; ++i) {
        if (!node[i].isReal() && !node[i].isInt()) throw RigFileError(file, key, "non-numeric value");
        out(0, i) = static_cast<double>(node[i]);
      }
    }
  } else {
    throw RigFileError(file, key, "expected a matrix");
  }
  if (!out.allFinite()) throw RigFileError(file, key, "contains NaN or infinite values");
  return out;
}

Eigen::Matrix3d Read3x3(const cv::FileNode& node, const std::string& file, const std::string& key) {
  Eigen::MatrixXd m = ReadMatrix(node, file, key);
  if (m.size() == 9 && (m.rows() == 1 || m.cols() == 1)) {
    Eigen::Matrix3d r;  // flat lists are row-major
    for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = m.rows() == 1 ? m(0, i) : m(i, 0);
    return r;
  }
  if (m.rows() != 3 || m.cols() != 3) {
    throw RigFileError(file, key, "expected 3x3, got " + std::to_string(m.rows()) + "x" +
                                      std::to_string(m.cols()));
  }
  return m;
}

std::vector<double> ReadVector(const cv::FileNode& node, const std::string& file, const std::string& key) {
  Eigen::MatrixXd m = ReadMatrix(node, file, key);
  if (m.rows() != 1 && m.cols() != 1) throw RigFileError(file, key, "expected a vector");
  std::vector<double> v(m.size());
  for (int i = 0; i < m.size(); ++i) v[i] = m.rows() == 1 ? m(0, i) : m(i, 0);
  return v;
}

int ReadPositiveInt(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (node.empty() || node.isNone()) throw RigFileError(file, key, "missing");
  if (!node.isInt() && !node.isReal()) throw RigFileError(file, key, "expected an integer");
  const double v = static_cast<double>(node);
  if (!(v >= 1 && v <= 100000) || v != std::floor(v)) {
    throw RigFileError(file, key, "expected a positive integer, got " + std::to_string(v));
  }
  return static_cast<int>(v);
}

CameraModel ReadCamera(const cv::FileStorage& fs, const std::string& file, const std::string& k_key,
                       const std::string& d_key, int width, int height) {
  const Eigen::Matrix3d k = Read3x3(fs[k_key], file, k_key);
  std::vector<double> d = ReadVector(fs[d_key], file, d_key);
  try {
    return CameraModel(k, d, width, height);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw RigFileError(file, what.find("distortion") != std::string::npos ? d_key : k_key, what);
  }
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

namespace {
// A string value OpenCV can write back: FileStorage takes a value starting with {, }, [ or ] for the
// start or end of a structure (SaveRig failed on the serial "}"), and control characters do not survive
// its YAML.
std::string ReadWritableString(const cv::FileNode& n, const std::string& path, const std::string& key) {
  const std::string value = static_cast<std::string>(n);
  if (!value.empty() && std::string("{}[]").find(value.front()) != std::string::npos)
    throw RigFileError(path, key, "'" + value + "': a value may not start with {, }, [ or ]");
  for (const char c : value)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) throw RigFileError(path, key, "holds a control character");
  return value;
}

// The reading, once the file is open; OpenCV asserts (cv::Exception) on a file whose top level is not
// a map of keys (fuzz_rig_yaml): LoadRig turns that into a RigFileError too.
StereoRig ReadRig(cv::FileStorage& fs, const std::string& path, RigLoadReport* report) {
  const int width = ReadPositiveInt(fs["image_width"], path, "image_width");
  const int height = ReadPositiveInt(fs["image_height"], path, "image_height");
  StereoRig rig;
  rig.left = ReadCamera(fs, path, "K1", "D1", width, height);
  rig.right = ReadCamera(fs, path, "K2", "D2", width, height);

  Eigen::Matrix3d r = Read3x3(fs["R"], path, "R");
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off >= 1e-2) {
    throw RigFileError(path, "R", "not a rotation: max |R^T R - I| = " + std::to_string(off) +
                                      " (at most 1e-2 is re-orthonormalised)");
  }
  if (r.determinant() <= 0) throw RigFileError(path, "R", "is a reflection (det < 0)");
  if (off > 1e-9) {
    r = NearestRotation(r);
    if (report) {
      std::ostringstream msg;
      msg << path << ": R re-orthonormalised (max |R^T R - I| was " << off << ")";
      report->warnings.push_back(msg.str());
    }
  }
  std::vector<double> t = ReadVector(fs["T"], path, "T");
  if (t.size() != 3) throw RigFileError(path, "T", "expected 3 values, got " + std::to_string(t.size()));
  const Eigen::Vector3d translation(t[0], t[1], t[2]);
  if (translation.norm() < 1.0) {
    throw RigFileError(path, "T", "baseline below 1 mm: T is in millimetres and the cameras must be apart");
  }
  rig.right_from_left.linear() = r;
  rig.right_from_left.translation() = translation;

  if (cv::FileNode n = fs["rms_reprojection"]; !n.empty() && !n.isNone()) {
    if (!n.isReal() && !n.isInt()) throw RigFileError(path, "rms_reprojection", "expected a number");
    const double rms = static_cast<double>(n);
    if (!(rms >= 0.0) || !std::isfinite(rms)) {
      throw RigFileError(path, "rms_reprojection", "must be a finite non-negative number");
    }
    rig.rms_reprojection_px = rms;
  }
  if (cv::FileNode n = fs["calibrated_at"]; !n.empty() && !n.isNone()) {
    if (!n.isString()) throw RigFileError(path, "calibrated_at", "expected an ISO date string");
    rig.calibrated_at = ReadWritableString(n, path, "calibrated_at");
  }
  if (cv::FileNode n = fs["camera_serials"]; !n.empty() && !n.isNone()) {
    if (!n.isSeq() || n.size() != 2) throw RigFileError(path, "camera_serials", "expected [left, right]");
    for (int i = 0; i < 2; ++i) {
      if (n[i].isString()) {
        rig.camera_serials.push_back(ReadWritableString(n[i], path, "camera_serials"));
      } else if (n[i].isInt()) {
        rig.camera_serials.push_back(std::to_string(static_cast<int>(n[i])));
      } else {
        throw RigFileError(path, "camera_serials", "expected strings");
      }
    }
  }
  return rig;
}

// OpenCV 4.6's YAML parser loops forever on some malformed files (found by fuzz_rig_yaml; kept in
// Testing/Fuzz/regressions/fuzz_rig_yaml/opencv_yaml_parser_loop.yml). So the file is parsed on a
// thread of its own, and a parse that has not finished within kParseDeadline is this file's error. A
// looping parse cannot be stopped: its thread is left to spin until the process exits, a cost only
// such a file incurs. A rig file of any real size parses in milliseconds.
constexpr std::chrono::seconds kParseDeadline{2};

// The loops found by the fuzzer, each refused here before OpenCV sees the file (the deadline above stays
// as a backstop):
// - A control character (a NUL in a comment: opencv_yaml_parser_loop_nul_in_comment.yml) sends
//   OpenCV's line reader round forever. YAML 1.2 (section 5.1) and JSON (RFC 8259, section 7) allow none but TAB, LF and CR
//   outside escapes, so a rig file of any format holding one is refused.
// - OpenCV's YAML parser ends the root collection early when a later line is indented less than the
//   root's first key, then scans on from there for another document and never advances past a '-'. A
//   rig file is one document whose keys start at the left margin, so a YAML file laid out otherwise is
//   refused.
void CheckRigFileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  bool yaml = !EndsWith(path, ".json") && !EndsWith(path, ".xml");
  bool in_document = false;
  for (int number = 1; std::getline(in, line); ++number) {
    for (const char c : line) {
      const auto byte = static_cast<unsigned char>(c);
      if ((byte < 0x20 && byte != '\t' && byte != '\r') || byte == 0x7F) {
        const char* hex = "0123456789ABCDEF";
        throw RigFileError(path, "", "line " + std::to_string(number) + ": control character 0x" + hex[byte >> 4] +
                                         hex[byte & 15] + " (a rig file is text)");
      }
    }
    if (!yaml) continue;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(' ');
    if (first == std::string::npos || line[first] == '#') continue;
    // A document end marker, even before the first key ("...-" there made OpenCV 4.6 loop).
    if (line.rfind("...", 0) == 0)
      throw RigFileError(path, "", "line " + std::to_string(number) + ": a rig file holds one YAML document, with no '...' end");
    if (!in_document) {
      if (line[0] == '%') continue;  // directives
      if (line.rfind("---", 0) == 0) {  // the document start, alone on its line (a second loop otherwise)
        const std::size_t rest = line.find_first_not_of(' ', 3);
        if (rest != std::string::npos && line[rest] != '#')
          throw RigFileError(path, "", "line " + std::to_string(number) + ": nothing may follow '---'");
        continue;
      }
      if (line[first] == '{' || line[first] == '<') {  // JSON or XML: another parser, no layout rules
        in_document = true;
        yaml = false;
        continue;
      }
      if (first != 0)
        throw RigFileError(path, "", "line " + std::to_string(number) +
                                         ": the first key must start at the left margin");
      in_document = true;
    } else if (line.rfind("---", 0) == 0) {
      throw RigFileError(path, "", "line " + std::to_string(number) + ": a rig file holds one YAML document");
    }
  }
}

std::unique_ptr<cv::FileStorage> OpenWithDeadline(const std::string& path) {
  struct Parse {
    std::mutex mutex;
    std::condition_variable finished;
    bool done = false;
    std::unique_ptr<cv::FileStorage> storage;
    std::exception_ptr error;
  };
  auto parse = std::make_shared<Parse>();
  std::thread([parse, path] {
    auto storage = std::make_unique<cv::FileStorage>();
    std::exception_ptr error;
    try {
      storage->open(path, cv::FileStorage::READ);
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(parse->mutex);
    parse->storage = std::move(storage);
    parse->error = error;
    parse->done = true;
    parse->finished.notify_all();
  }).detach();
  std::unique_lock<std::mutex> lock(parse->mutex);
  if (!parse->finished.wait_for(lock, kParseDeadline, [&] { return parse->done; })) {
    throw RigFileError(path, "", "cannot parse rig file: OpenCV's parser did not finish within " +
                                     std::to_string(kParseDeadline.count()) + " s (malformed YAML)");
  }
  if (parse->error) std::rethrow_exception(parse->error);
  if (!parse->storage->isOpened()) throw RigFileError(path, "", "cannot parse rig file");
  return std::move(parse->storage);
}
}  // namespace

StereoRig LoadRig(const std::string& path, RigLoadReport* report) {
  {
    std::ifstream probe(path);
    if (!probe) throw RigFileError(path, "", "cannot open rig file");
  }
  // OpenCV's parser reports most malformed files as cv::Exception, but some (a mangled key before a
  // matrix) escape it as std::length_error or std::bad_alloc: every one is this file's error.
  try {
    CheckRigFileText(path);
    const std::unique_ptr<cv::FileStorage> fs = OpenWithDeadline(path);
    return ReadRig(*fs, path, report);
  } catch (const RigFileError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw RigFileError(path, "", std::string("cannot parse rig file: ") + e.err);
  } catch (const std::exception& e) {
    throw RigFileError(path, "", std::string("cannot parse rig file: ") + e.what());
  }
}

void SaveRig(const StereoRig& rig, const std::string& path) {
  cv::FileStorage fs;
  const int flags = cv::FileStorage::WRITE | (EndsWith(path, ".json") ? cv::FileStorage::FORMAT_JSON
                                                                      : cv::FileStorage::FORMAT_YAML);
  try {
    if (!fs.open(path, flags)) throw RigFileError(path, "", "cannot write rig file");
  } catch (const cv::Exception& e) {
    throw RigFileError(path, "", std::string("cannot write rig file: ") + e.err);
  }
  auto to_cv = [](const Eigen::MatrixXd& m) {
    cv::Mat out;
    cv::eigen2cv(m, out);
    return out;
  };
  auto distortion_row = [](const CameraModel& c) {
    std::vector<double> d = c.distortion();
    // Write the shortest OpenCV vector that holds every non-zero coefficient.
    std::size_t n = 5;
    for (std::size_t i = 5; i < d.size(); ++i) {
      if (d[i] != 0.0) n = i < 8 ? 8 : 12;
    }
    d.resize(n);
    return cv::Mat(d, true).reshape(1, 1);
  };
  fs << "image_width" << rig.left.width() << "image_height" << rig.left.height();
  fs << "K1" << to_cv(rig.left.camera_matrix()) << "D1" << distortion_row(rig.left);
  fs << "K2" << to_cv(rig.right.camera_matrix()) << "D2" << distortion_row(rig.right);
  fs << "R" << to_cv(rig.right_from_left.linear()) << "T"
     << to_cv(Eigen::MatrixXd(rig.right_from_left.translation()));
  if (rig.rms_reprojection_px) fs << "rms_reprojection" << *rig.rms_reprojection_px;
  if (!rig.calibrated_at.empty()) fs << "calibrated_at" << rig.calibrated_at;
  if (rig.camera_serials.size() == 2) {
    fs << "camera_serials" << "[" << rig.camera_serials[0] << rig.camera_serials[1] << "]";
  }
  fs.release();
}

StereoRig PaperRig() {
  // Eq. (24)-(28) of the paper; extrinsics converted as described in Resources/Rigs/paper_rig.yml.
  Eigen::Matrix3d k;
  k << 1751.783, 0.3731, 641.047, 0, 1749.971, 495.806, 0, 0, 1;
  StereoRig rig;
  rig.left = CameraModel(k, {-0.094, 0.34, -5.412e-4, -0.007, -0.05}, 1280, 1024);
  rig.right = CameraModel(k, {-0.054, 1.197, -7.05e-4, -7.7e-4, -10.305}, 1280, 1024);
  Eigen::Matrix3d left_from_right;
  left_from_right << 0.998, -0.016, -0.056, 0.013, 0.998, -0.043, 0.057, 0.042, 0.997;
  const Eigen::Matrix3d r = NearestRotation(left_from_right).transpose();
  rig.right_from_left.linear() = r;
  rig.right_from_left.translation() = -r * Eigen::Vector3d(429.585, 4.763, 2.711);
  rig.calibrated_at = "2022-01-01";
  return rig;
}

}  // namespace nir
