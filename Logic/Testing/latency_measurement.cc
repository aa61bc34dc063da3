// Latency measurement of the live tracker (see latency_measurement.h).
#include "Testing/latency_measurement.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "Session/run_publishers.h"
#include "Streaming/openigtlink_server.h"

namespace nir {
namespace {

// Frames from memory, paced like a camera pair.
class MemorySource : public FrameSource {
 public:
  MemorySource(const std::vector<StereoFrame>& frames, double rate_hz, double seconds)
      : frames_(frames), rate_hz_(rate_hz), count_(static_cast<std::int64_t>(seconds * rate_hz)) {}
  std::optional<StereoFrame> Next() override {
    if (next_ >= count_) return std::nullopt;
    if (!start_) start_ = std::chrono::steady_clock::now();
    std::this_thread::sleep_until(*start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(static_cast<double>(next_) / rate_hz_)));
    StereoFrame f = frames_[static_cast<std::size_t>(next_) % frames_.size()];  // shares the pixels
    f.index = next_;
    f.timestamp_left = f.timestamp_right = static_cast<double>(next_) / rate_hz_;
    ++next_;
    return f;
  }
  std::string Describe() const override { return "frames in memory"; }

 private:
  const std::vector<StereoFrame>& frames_;
  double rate_hz_;
  std::int64_t count_, next_ = 0;
  std::optional<std::chrono::steady_clock::time_point> start_;
};

int Connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    throw std::runtime_error("latency benchmark: cannot connect a client to the server");
  }
  return fd;
}

}  // namespace

StreamingLatencyResult MeasureStreamingLatency(const std::vector<StereoFrame>& frames, FrameFunction function,
                                               const std::vector<ToolDefinition>& tools,
                                               const StreamingLatencyOptions& options) {
  if (frames.empty()) throw std::invalid_argument("latency benchmark: no frames");
  if (!(options.rate_hz > 0)) throw std::invalid_argument("latency benchmark: rate must be > 0");
  ServerOptions server_options;
  server_options.port = 0;
  server_options.client_queue_frames = options.client_queue_frames;
  OpenIGTLinkServer server(tools, std::nullopt, server_options);

  std::vector<std::string> names;
  for (const auto& t : tools) names.push_back(t.name);
  Pipeline pipeline(std::make_unique<MemorySource>(frames, options.rate_hz, options.warmup_s + options.duration_s),
                    std::move(function), names);
  PipelineMetrics& metrics = pipeline.metrics();
  const std::int64_t first_counted = static_cast<std::int64_t>(options.warmup_s * options.rate_hz);
  LatencyHistogram end_to_end;
  std::mutex histogram_mutex;
  // The pipeline feeds the server as in `serve` (ConnectPublishers); the frame-written observer is then
  // replaced by one that leaves out the warm-up frames.
  RunPublishers publishers;
  publishers.server = &server;
  ConnectPublishers(pipeline, publishers);
  server.SetFrameWrittenObserver([&](const FrameWritten& w) {
    if (w.frame_index < first_counted) return;
    std::lock_guard<std::mutex> lock(histogram_mutex);
    end_to_end.Add(std::chrono::duration<double, std::milli>(w.written - w.available).count());
  });
  server.Start();

  std::vector<int> fds;
  for (int i = 0; i < options.clients; ++i) fds.push_back(Connect(server.port()));
  // One thread drains every client socket (epoll): N real clients would run elsewhere; N reader threads
  // here would wake N times per frame on the tracker's own two cores.
  const int epoll_fd = ::epoll_create1(0);
  if (epoll_fd < 0) throw std::runtime_error("latency benchmark: epoll_create1 failed");
  for (int fd : fds) {
    epoll_event event{};
    event.events = EPOLLIN;
    event.data.fd = fd;
    ::epoll_ctl(epoll_fd, EPOLL_CTL_ADD, fd, &event);
  }
  std::thread reader([epoll_fd, open = fds.size()]() mutable {
    char buffer[65536];
    epoll_event events[64];
    while (open > 0) {
      const int n = ::epoll_wait(epoll_fd, events, 64, 1000);
      for (int i = 0; i < n; ++i) {
        const ssize_t got = ::recv(events[i].data.fd, buffer, sizeof(buffer), 0);
        if (got <= 0) {
          ::epoll_ctl(epoll_fd, EPOLL_CTL_DEL, events[i].data.fd, nullptr);
          --open;
        }
      }
    }
  });
  while (server.client_count() < static_cast<std::size_t>(options.clients))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));

  pipeline.Start();
  pipeline.WaitFinished(std::chrono::milliseconds(static_cast<int>((options.warmup_s + options.duration_s) * 1000 + 30000)));
  // Let the last frames reach the clients.
  for (int i = 0; i < 200; ++i) {
    const ServerStats s = server.stats();
    if (s.frames_written + s.frames_dropped >= s.frames_queued) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  pipeline.Stop();
  const ServerStats stats = server.stats();
  server.Stop();  // closes the clients' connections: the reader ends
  reader.join();
  ::close(epoll_fd);
  for (int fd : fds) ::close(fd);

  const MetricsSnapshot total = metrics.Total();
  StreamingLatencyResult r;
  {
    std::lock_guard<std::mutex> lock(histogram_mutex);
    r.end_to_end = Summarize(end_to_end);
  }
  r.process = total.stages[static_cast<int>(Stage::kProcess)];
  r.queue = total.stages[static_cast<int>(Stage::kQueue)];
  r.frames_offered = total.frames_captured;
  r.frames_processed = total.frames_processed;
  r.frames_dropped = total.frames_dropped;
  r.client_frames_dropped = stats.frames_dropped;
  r.offered_rate_hz = total.capture_fps;
  r.processed_rate_hz = total.processed_fps;
  r.clients = options.clients;
  r.tools = static_cast<int>(tools.size());
  return r;
}

nlohmann::json StreamingLatencyToJson(const StreamingLatencyResult& r) {
  auto summary = [](const LatencySummary& s) {
    return nlohmann::json{{"count", s.count}, {"p50_ms", s.p50_ms}, {"p99_ms", s.p99_ms}, {"mean_ms", s.mean_ms}, {"max_ms", s.max_ms}};
  };
  return {{"p50_ms", r.end_to_end.p50_ms},
          {"p99_ms", r.end_to_end.p99_ms},
          {"end_to_end", summary(r.end_to_end)},
          {"process", summary(r.process)},
          {"queue", summary(r.queue)},
          {"offered_rate_hz", r.offered_rate_hz},
          {"processed_rate_hz", r.processed_rate_hz},
          {"frames_offered", r.frames_offered},
          {"frames_processed", r.frames_processed},
          {"frames_dropped", r.frames_dropped},
          {"client_frames_dropped", r.client_frames_dropped},
          {"clients", r.clients},
          {"tools", r.tools}};
}

}  // namespace nir
