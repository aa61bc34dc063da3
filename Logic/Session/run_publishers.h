// Where a running pipeline's tracked frames go, wired in one place for every front end: the
// OpenIGTLink server (and its frame-written latency into the pipeline's metrics), the lock-guarded
// latest-pose buffer that a GUI timer reads (the Slicer module), and a latest-frame buffer (`view`).
// Publishers run on the pipeline's processing thread and must not block.
#pragma once

#include "Geometry/tool_pose.h"
#include "Tracking/latest_frame_buffer.h"

namespace nir {

class LatestPoseBuffer;
class OpenIGTLinkServer;
class Pipeline;

struct RunPublishers {
  OpenIGTLinkServer* server = nullptr;            // Publish() every frame; latency -> metrics
  LatestPoseBuffer* poses = nullptr;              // Put() every frame
  LatestFrameBuffer<TrackedFrame>* frames = nullptr;  // Put() every frame
};

// Call before pipeline.Start(); the targets must outlive the pipeline's run.
void ConnectPublishers(Pipeline& pipeline, const RunPublishers& publishers);

// The same for a front end without a server of its own (publishers.server must be null; throws
// std::invalid_argument otherwise): the Slicer module, which must not load a second OpenIGTLink
// beside SlicerOpenIGTLink's. Defined in its own file (local_publishers.cc), so that linking it does
// not pull the server, and with it libOpenIGTLink, into the caller.
void ConnectLocalPublishers(Pipeline& pipeline, const RunPublishers& publishers);

}  // namespace nir
