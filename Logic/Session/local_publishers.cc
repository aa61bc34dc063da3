// ConnectLocalPublishers (run_publishers.h): the latest-pose and latest-frame buffers without the
// OpenIGTLink server. Kept apart from run_publishers.cc, which references the server, so that a
// static link of this function needs nothing of nir_streaming or libOpenIGTLink.
#include "Session/run_publishers.h"

#include <stdexcept>

#include "Tracking/latest_pose_buffer.h"
#include "Tracking/pipeline.h"

namespace nir {

void ConnectLocalPublishers(Pipeline& pipeline, const RunPublishers& p) {
  if (p.server) throw std::invalid_argument("ConnectLocalPublishers: a server needs ConnectPublishers");
  if (!p.poses && !p.frames) return;
  pipeline.AddPublisher([poses = p.poses, frames = p.frames](const PublishedFrame& frame) {
    if (poses) poses->Put(frame.tracked);
    if (frames) frames->Put(frame.tracked);
  });
}

}  // namespace nir
