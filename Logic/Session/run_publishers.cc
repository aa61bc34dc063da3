#include "Session/run_publishers.h"

#include <chrono>

#include "Streaming/openigtlink_server.h"
#include "Tracking/latest_pose_buffer.h"
#include "Tracking/pipeline.h"

namespace nir {

void ConnectPublishers(Pipeline& pipeline, const RunPublishers& p) {
  if (p.server) {
    PipelineMetrics& metrics = pipeline.metrics();
    p.server->SetFrameWrittenObserver([&metrics](const FrameWritten& w) {
      metrics.RecordLatency(Stage::kEndToEnd, std::chrono::duration<double, std::milli>(w.written - w.available).count());
    });
  }
  if (!p.server && !p.poses && !p.frames) return;
  pipeline.AddPublisher([server = p.server, poses = p.poses, frames = p.frames](const PublishedFrame& frame) {
    if (poses) poses->Put(frame.tracked);
    if (frames) frames->Put(frame.tracked);
    if (server) server->Publish(frame.tracked, frame.index, frame.available);
  });
}

}  // namespace nir
