// ConnectLocalPublishers (run_publishers.h): a simulated run of 20 frames reaches the latest-pose and
// latest-frame buffers, every frame, with the tools OpenRun configured; a server is refused.
#include "Session/run_publishers.h"

#include <gtest/gtest.h>

#include <chrono>

#include "Session/run_setup.h"
#include "Streaming/openigtlink_server.h"
#include "Tracking/latest_pose_buffer.h"
#include "Tracking/pipeline.h"

namespace nir {
namespace {

TEST(LocalPublishers, EveryFrameReachesBothBuffers) {
  RunRequest request;
  request.rate_hz = 0.0;
  RunSetup setup = OpenRun(request);
  const std::vector<std::string> names = setup.tool_names();
  auto processor = setup.MakeProcessor();
  PipelineOptions options;
  options.max_frames = 20;
  Pipeline pipeline(std::move(setup.source), MakeFrameFunction(processor), names, options);
  LatestPoseBuffer poses(names);
  LatestFrameBuffer<TrackedFrame> frames;
  RunPublishers publishers;
  publishers.poses = &poses;
  publishers.frames = &frames;
  ConnectLocalPublishers(pipeline, publishers);
  pipeline.Start();
  ASSERT_TRUE(pipeline.WaitFinished(std::chrono::seconds(120)));
  EXPECT_FALSE(pipeline.error().has_value());
  const PoseSnapshot snapshot = poses.Latest();
  EXPECT_EQ(snapshot.sequence, 20u);
  ASSERT_EQ(snapshot.tools.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(snapshot.tools[i].pose.name, names[i]);
    EXPECT_EQ(snapshot.tools[i].reports, 20u);
  }
  EXPECT_GT(snapshot.tools[0].visible_reports, 0u);  // the default scene's stylus is tracked
  EXPECT_EQ(frames.put_count(), 20u);
  const std::optional<TrackedFrame> last = frames.TakeFor(std::chrono::milliseconds(0));
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->frame, snapshot.frame);
}

TEST(LocalPublishers, RefusesAServer) {
  RunRequest request;
  RunSetup setup = OpenRun(request);
  const std::vector<std::string> names = setup.tool_names();
  Pipeline pipeline(std::move(setup.source), MakeFrameFunction(setup.MakeProcessor()), names);
  OpenIGTLinkServer server(setup.tools);
  RunPublishers publishers;
  publishers.server = &server;
  EXPECT_THROW(ConnectLocalPublishers(pipeline, publishers), std::invalid_argument);
}

}  // namespace
}  // namespace nir
