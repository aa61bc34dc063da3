// The run setup's defaults and refusals (Logic/Session/run_setup.h), on real files: the project's
// rig and tools, and a sequence folder written by the simulator.
#include "Session/run_setup.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "Sequence/sequence_folder.h"
#include "Simulation/scene.h"
#include "Tracking/serve_config.h"

namespace nir {
namespace {

namespace fs = std::filesystem;

const std::string kRig = std::string(NIR_RESOURCES_DIR) + "/Rigs/paper_rig.yml";
const std::string kTools = std::string(NIR_RESOURCES_DIR) + "/Tools";

// A sequence folder with one dark image pair in left/ and right/, but neither rig.yml nor tools/.
std::string BareSequence(const std::string& name) {
  const fs::path folder = fs::path(NIR_TEST_TMP_DIR) / name;
  fs::remove_all(folder);
  fs::create_directories(folder / "left");
  fs::create_directories(folder / "right");
  const cv::Mat dark(16, 16, CV_8UC1, cv::Scalar(0));
  cv::imwrite((folder / "left" / "0000.png").string(), dark);
  cv::imwrite((folder / "right" / "0000.png").string(), dark);
  return folder.string();
}

TEST(RunSetup, SimulationIsTheDefaultWithTheScenesRigAndTools) {
  RunRequest request;
  request.rate_hz = 0.0;
  RunSetup setup = OpenRun(request);
  const Scene scene = DefaultScene();
  ASSERT_EQ(setup.tools.size(), scene.tools.size());
  for (std::size_t i = 0; i < scene.tools.size(); ++i) EXPECT_EQ(setup.tools[i].name, scene.tools[i].definition.name);
  EXPECT_EQ(setup.rig.left.fx(), scene.rig.left.fx());
  ASSERT_TRUE(setup.source);
  EXPECT_TRUE(setup.source->Next().has_value());
}

TEST(RunSetup, SimulationRefusesARigFile) {
  RunRequest request;
  request.rig = kRig;
  EXPECT_THROW(OpenRun(request), std::invalid_argument);
}

TEST(RunSetup, SequenceWithoutRigOrToolsIsRefusedNamingTheFolder) {
  RunRequest request;
  request.input = BareSequence("run_setup_bare");
  try {
    OpenRun(request);
    FAIL() << "a sequence without rig.yml was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig.yml"), std::string::npos) << e.what();
  }
  request.rig = kRig;
  try {
    OpenRun(request);
    FAIL() << "a sequence without tools/ was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tools/"), std::string::npos) << e.what();
  }
  request.tools = {kTools};
  const RunSetup setup = OpenRun(request);
  EXPECT_EQ(setup.tools.size(), 3u);
}

TEST(RunSetup, CamerasNeedTwoIdsAndARig) {
  EXPECT_THROW(ParseCameraPair("left-only"), std::invalid_argument);
  EXPECT_THROW(ParseCameraPair("a,b,c"), std::invalid_argument);
  EXPECT_THROW(ParseCameraPair(",b"), std::invalid_argument);
  EXPECT_EQ(ParseCameraPair("L,R"), (std::vector<std::string>{"L", "R"}));
  RunRequest request;
  request.cameras = {"L", "R"};
#ifdef NIR_HAVE_ARAVIS
  try {
    OpenRun(request);
    FAIL() << "cameras without a rig were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--rig"), std::string::npos) << e.what();
  }
#else
  EXPECT_THROW(OpenRun(request), std::runtime_error);
#endif
}

TEST(RunSetup, ServeConfigCarriesProcessingOptions) {
  ServeConfig config;
  config.detector = "paper";
  config.recognizer = "paper";
  config.max_tip_error = 0.7;
  config.marker_allowance = 0.1;
  config.reference = "ToolB";
  config.rate = 30.0;
  const RunRequest request = RunRequestFromServeConfig(config);
  EXPECT_EQ(request.processor.detector, "paper");
  EXPECT_EQ(request.processor.recognizer, "paper");
  EXPECT_DOUBLE_EQ(request.processor.pose.max_tip_error_mm, 0.7);
  EXPECT_DOUBLE_EQ(request.processor.pose.marker_model_sigma_mm, 0.1);
  ASSERT_TRUE(request.processor.pose.reference_tool.has_value());
  EXPECT_EQ(*request.processor.pose.reference_tool, "ToolB");
  EXPECT_DOUBLE_EQ(request.rate_hz, 30.0);
  EXPECT_THROW(MakeProcessorOptions("default", "default", "nonsense", 0.5, 0.05, ""), std::exception);
}

}  // namespace
}  // namespace nir
