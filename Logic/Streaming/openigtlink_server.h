// The tracker's OpenIGTLink server: what PlusServer is to PLUS, for NIRTracker. Any OpenIGTLink
// client (3D Slicer's OpenIGTLinkIF, pyigtl, PLUS clients, libopenigtlink programs) connects over TCP
// and receives every frame's TRANSFORMs (tracker_messages.h); TDATA after STT_TDATA until STP_TDATA;
// STATUS as keep-alive when nothing else was sent for a while and as the reply to GET_STATUS.
//
// Header version per client, as PlusServer does it (PlusLib src/PlusServer/vtkPlusOpenIGTLinkServer.cxx,
// DataReceiverThread): a client starts at header v1 and is answered with the highest header version it
// has itself sent, capped at max_header_version (a v3 client is served at v2 and kept), so pyigtl
// (which sends v1 unless told otherwise) and PLUS/Slicer clients that greet with a v2 STATUS both get
// what they read.
//
// Invalid tools: no TRANSFORM (PlusServer's default SendValidTransformsOnly); send_invalid gives its
// other mode (tracker_messages.h). Tips (<Tool>TipTo<Tool>) on connect, on a header upgrade and at
// least every tip_interval_s, so a Slicer node deleted by the user comes back.
//
// Commands (plus_commands.h): COMMAND and STRING CMD_<uid> are answered as PlusServer answers them:
// RequestChannelIds, RequestDeviceIds, RequestDeviceChannelIds, GetTransform (the latest frame's pose,
// FAIL when the tool is not valid), StartRecording / StopRecording (with a LiveRecorder), FAIL
// "Unknown command type requested." for anything else, unless the owner added a command of its own
// (AddCommand: nirtrack serve's AcceptRig). One device "NIRTracker" with one output
// channel "TrackerStream", and "CaptureDevice" (a VirtualCapture) when recording is enabled.
//
// At most max_clients clients: one more gets a STATUS (code BUSY, error name "TooManyClients") saying
// so and is closed; the others are served on.
//
// Threads: one accept thread and one thread per client. Publish() never blocks on a client: it
// appends to each client's bounded queue (oldest frame dropped and counted when full), so a slow,
// stalled or vanished client never delays tracking or the other clients. A client that sends bytes
// that are not OpenIGTLink (bad header, bad CRC, oversized body) is disconnected; the server goes on.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "Geometry/tool_definition.h"
#include "Geometry/tool_pose.h"
#include "Streaming/plus_commands.h"
#include "Streaming/tracker_messages.h"

namespace nir {

class ServerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ServerOptions {
  std::string host = "127.0.0.1";     // other interfaces only when asked ("0.0.0.0" for all)
  int port = 18944;                   // 0: a free port chosen by the OS (see port())
  std::size_t client_queue_frames = 16;  // per client; the oldest frame is dropped beyond this
  double keepalive_s = 0.5;           // STATUS to a client that was sent nothing for this long
  double stale_after_s = 0.25;        // no frame for this long: v2 clients get every tool MISSING
  double stall_timeout_s = 10.0;      // a client that takes no bytes this long while data waits is dropped
  std::uint64_t max_body_bytes = 1 << 20;  // larger incoming messages count as garbage
  int max_header_version = 2;
  std::size_t max_clients = 32;       // one more is refused (STATUS BUSY) and closed
  bool send_invalid = false;          // PlusServer SendValidTransformsOnly = !send_invalid
  double tip_interval_s = 1.0;        // tips re-sent to each client at least this often
};

class LiveRecorder;
constexpr const char* kTrackerChannelId = "TrackerStream";
constexpr const char* kCaptureDeviceId = "CaptureDevice";

using SteadyClock = std::chrono::steady_clock;

// The last byte of one frame's TRANSFORMs was handed to one client's socket.
struct FrameWritten {
  std::int64_t frame_index = 0;
  SteadyClock::time_point available;  // when the frame left its source
  SteadyClock::time_point written;
  int client_id = 0;
};

struct ServerStats {
  std::size_t clients_connected = 0;
  std::uint64_t clients_accepted = 0;
  std::uint64_t clients_rejected_garbage = 0;
  std::uint64_t clients_rejected_stalled = 0;
  std::uint64_t clients_refused = 0;  // over max_clients
  std::uint64_t commands_answered = 0;
  std::uint64_t frames_published = 0;
  std::uint64_t frames_queued = 0;    // summed over clients
  std::uint64_t frames_written = 0;   // summed over clients
  std::uint64_t frames_dropped = 0;   // summed over clients: oldest dropped from a full queue
  std::uint64_t bytes_written = 0;
};

class OpenIGTLinkServer {
 public:
  // Throws std::invalid_argument for device names over 20 characters or an unknown reference tool.
  OpenIGTLinkServer(const std::vector<ToolDefinition>& tools,
                    std::optional<std::string> reference_tool = std::nullopt,
                    ServerOptions options = {});
  ~OpenIGTLinkServer();
  OpenIGTLinkServer(const OpenIGTLinkServer&) = delete;
  OpenIGTLinkServer& operator=(const OpenIGTLinkServer&) = delete;

  // Binds and listens. Throws ServerError with the reason (e.g. "port 18944 on 127.0.0.1 is already
  // in use") when it cannot.
  void Start();
  void Stop();  // closes every client; idempotent
  const std::string& host() const { return options_.host; }
  int port() const { return bound_port_; }  // the bound port (resolves --port 0)

  // Queues one frame for every client and returns at once. `frame_index` and `available` identify
  // the frame in FrameWritten events.
  void Publish(const TrackedFrame& frame, std::int64_t frame_index, SteadyClock::time_point available);
  // Text of keep-alive STATUS messages (e.g. the current metrics line).
  void SetStatusText(const std::string& text);
  // A STATUS sent to every connected client now (as PlusServer's KeepAlive sends one to each client,
  // vtkPlusOpenIGTLinkServer.cxx), e.g. when the rig's health changes; also the keep-alive text from now
  // on. code per igtl::StatusMessage (1 OK, 13 NOT_READY); error_name at most 19 characters.
  void BroadcastStatus(int code, const std::string& text, const std::string& error_name = "");
  // Called from client threads; keep it short. Set before Start().
  void SetFrameWrittenObserver(std::function<void(const FrameWritten&)> observer);
  // Enables StartRecording / StopRecording. Set before Start(); must outlive the server's run.
  void SetRecorder(LiveRecorder* recorder) { recorder_ = recorder; }
  // A command beyond PlusServer's, answered by `handler` on the client's thread in both command forms.
  // Set before Start(); a name PlusServer's commands use is refused (std::invalid_argument).
  using CommandHandler = std::function<CommandResult(const PlusCommand&)>;
  void AddCommand(const std::string& name, CommandHandler handler);

  ServerStats stats() const;
  std::size_t client_count() const;
  const TrackerMessages& messages() const { return messages_; }

 private:
  struct Client;
  void AcceptLoop();
  void ClientLoop(Client& client);
  bool HandleIncoming(Client& client, std::string& reason);
  bool WritePending(Client& client);
  void Enqueue(Client& client, std::shared_ptr<const std::string> bytes, bool is_frame,
               std::int64_t frame_index, SteadyClock::time_point available);
  void ReapFinishedClients();
  void RefuseClient(int fd, const std::string& peer);
  CommandResult Execute(const PlusCommand& command, int header_version);
  CommandResult GetTransform(const PlusCommand& command);
  CommandResult Recording(const PlusCommand& command);

  TrackerMessages messages_;
  ServerOptions options_;
  int listen_fd_ = -1;
  int stop_fd_ = -1;  // eventfd: wakes the accept thread on Stop()
  int bound_port_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread accept_thread_;
  mutable std::mutex clients_mutex_;
  std::vector<std::unique_ptr<Client>> clients_;
  int next_client_id_ = 1;
  std::function<void(const FrameWritten&)> observer_;
  mutable std::mutex status_mutex_;
  std::string status_text_ = "NIRTracker";
  std::atomic<std::uint64_t> publish_seq_{0};
  std::atomic<std::int64_t> last_publish_ns_{0};
  std::atomic<double> last_frame_timestamp_{0.0};
  LiveRecorder* recorder_ = nullptr;
  std::map<std::string, CommandHandler> extra_commands_;
  mutable std::mutex latest_mutex_;
  std::optional<TrackedFrame> latest_frame_;  // for GetTransform
  SteadyClock::time_point latest_published_{};
  // Totals (clients that left included).
  std::atomic<std::uint64_t> accepted_{0}, garbage_{0}, stalled_{0}, published_{0}, queued_{0},
      written_{0}, dropped_{0}, bytes_{0}, refused_{0}, commands_{0};
};

}  // namespace nir
