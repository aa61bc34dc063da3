// OpenIGTLink server over POSIX sockets (libopenigtlink 1.11's ServerSocket binds every interface and
// cannot report a bound port of 0, so the sockets are our own; every message is packed by the
// library, header v2 added by igtl_header_v2). Behaviour follows PlusServer (PlusLib
// src/PlusServer/vtkPlusOpenIGTLinkServer.cxx): per-client header version, keep-alive, TDATA on
// request, valid transforms only, commands answered (vtkPlusCommandProcessor.cxx and Commands/).
#include "Streaming/openigtlink_server.h"

#include <algorithm>
#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <igtlMessageHeader.h>
#include <igtlTrackingDataMessage.h>
#include <igtl_tdata.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <sstream>

#include "Streaming/igtl_header_v2.h"
#include "Streaming/live_recorder.h"

namespace nir {
namespace {

double UtcNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch()).count();
}

void Wake(int fd) {
  const std::uint64_t one = 1;
  [[maybe_unused]] ssize_t n = ::write(fd, &one, sizeof(one));
}
void Drain(int fd) {
  std::uint64_t value;
  [[maybe_unused]] ssize_t n = ::read(fd, &value, sizeof(value));
}

std::string PeerName(const sockaddr_in& addr) {
  char buf[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &addr.sin_addr, buf, sizeof(buf));
  return std::string(buf) + ":" + std::to_string(ntohs(addr.sin_port));
}

// The content of STT_TDATA, read by libopenigtlink from a header-v1 rendering of the message.
int TrackingResolutionMs(const igtl2::MessageHeader& header, const igtl2::ParsedBody& body) {
  // libopenigtlink's UnpackBody reads IGTL_STT_TDATA_SIZE bytes whatever the body holds: a shorter
  // STT_TDATA was a heap over-read (fuzz_igtl_messages, fuzz_serve_client). No resolution given: 0.
  if (body.content_size < IGTL_STT_TDATA_SIZE) return 0;
  const std::string v1 = igtl2::AsHeaderV1(header, body.content, body.content_size);
  auto igtl_header = igtl::MessageHeader::New();
  igtl_header->InitPack();
  std::memcpy(igtl_header->GetPackPointer(), v1.data(), igtl2::kHeaderSize);
  igtl_header->Unpack();
  auto start = igtl::StartTrackingDataMessage::New();
  start->SetMessageHeader(igtl_header);
  start->AllocatePack();
  if (body.content_size > 0)
    std::memcpy(start->GetPackBodyPointer(), body.content, body.content_size);
  if (!(start->Unpack(0) & igtl::MessageHeader::UNPACK_BODY)) return 0;
  return std::max(0, static_cast<int>(start->GetResolution()));
}

}  // namespace

struct OpenIGTLinkServer::Client {
  struct Batch {
    std::shared_ptr<const std::string> bytes;
    bool is_frame = false;
    std::int64_t frame_index = 0;
    SteadyClock::time_point available;
  };
  int id = 0;
  int fd = -1;
  int wake_fd = -1;
  std::string peer;
  std::atomic<int> header_version{1};
  std::atomic<bool> tdata_requested{false};
  std::atomic<int> tdata_resolution_ms{0};
  SteadyClock::time_point last_tdata{};
  std::mutex mutex;  // guards queue
  std::deque<Batch> queue;
  std::atomic<bool> finished{false};
  std::atomic<std::int64_t> last_enqueue_ns{0};
  // Writing: whoever holds write_mutex (the client thread, or Publish() trying a direct write) owns
  // the socket's send side and the batch in flight.
  std::mutex write_mutex;
  Batch in_flight;
  std::size_t in_flight_sent = 0;  // bytes of in_flight.bytes already sent; in_flight.bytes null: none
  std::atomic<bool> write_failed{false};
  std::string write_error;
  SteadyClock::time_point last_progress = SteadyClock::now();
  std::uint64_t missing_sent_for_seq = ~0ULL;
  SteadyClock::time_point last_tips{};  // guarded by the server's clients_mutex_ (Publish)
  std::thread thread;
  // Receive state (client thread only).
  std::string inbox;
};

OpenIGTLinkServer::OpenIGTLinkServer(const std::vector<ToolDefinition>& tools,
                                     std::optional<std::string> reference_tool, ServerOptions options)
    : messages_(tools, std::move(reference_tool)), options_(std::move(options)) {}

OpenIGTLinkServer::~OpenIGTLinkServer() { Stop(); }

void OpenIGTLinkServer::Start() {
  if (listen_fd_ >= 0) return;
  if (options_.port < 0 || options_.port > 65535)
    throw ServerError("port " + std::to_string(options_.port) + " is not a TCP port (0..65535)");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(options_.port));
  const std::string host = options_.host.empty() ? "127.0.0.1" : options_.host;
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    addrinfo hints{}, *found = nullptr;
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    if (::getaddrinfo(host.c_str(), nullptr, &hints, &found) != 0 || !found)
      throw ServerError("cannot resolve host '" + host + "' (give an IPv4 address or a host name)");
    addr.sin_addr = reinterpret_cast<sockaddr_in*>(found->ai_addr)->sin_addr;
    ::freeaddrinfo(found);
  }
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw ServerError(std::string("cannot create a socket: ") + std::strerror(errno));
  const int yes = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EADDRINUSE)
      throw ServerError("port " + std::to_string(options_.port) + " on " + host +
                        " is already in use (another nirtrack serve or PlusServer?); choose another "
                        "with --port");
    throw ServerError("cannot bind " + host + ":" + std::to_string(options_.port) + ": " +
                      std::strerror(err));
  }
  if (::listen(fd, 16) != 0) {
    const int err = errno;
    ::close(fd);
    throw ServerError(std::string("cannot listen: ") + std::strerror(err));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof(bound);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  bound_port_ = ntohs(bound.sin_port);
  listen_fd_ = fd;
  stop_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  stopping_ = false;
  accept_thread_ = std::thread([this] { AcceptLoop(); });
}

void OpenIGTLinkServer::Stop() {
  if (listen_fd_ < 0) return;
  stopping_ = true;
  Wake(stop_fd_);
  if (accept_thread_.joinable()) accept_thread_.join();
  std::vector<std::unique_ptr<Client>> clients;
  {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    clients.swap(clients_);
  }
  for (auto& c : clients) Wake(c->wake_fd);
  for (auto& c : clients) {
    if (c->thread.joinable()) c->thread.join();
    ::close(c->wake_fd);
  }
  ::close(listen_fd_);
  ::close(stop_fd_);
  listen_fd_ = stop_fd_ = -1;
}

void OpenIGTLinkServer::ReapFinishedClients() {
  std::vector<std::unique_ptr<Client>> finished;
  {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    auto it = std::stable_partition(clients_.begin(), clients_.end(),
                                    [](const auto& c) { return !c->finished.load(); });
    for (auto i = it; i != clients_.end(); ++i) finished.push_back(std::move(*i));
    clients_.erase(it, clients_.end());
  }
  for (auto& c : finished) {
    if (c->thread.joinable()) c->thread.join();
    ::close(c->wake_fd);
  }
}

void OpenIGTLinkServer::AcceptLoop() {
  while (!stopping_) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    const int n = ::poll(fds, 2, 200);
    ReapFinishedClients();
    if (n <= 0 || stopping_) continue;
    if (!(fds[0].revents & POLLIN)) continue;
    sockaddr_in peer{};
    socklen_t len = sizeof(peer);
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) continue;
    if (client_count() >= options_.max_clients) {
      RefuseClient(fd, PeerName(peer));
      continue;
    }
    const int yes = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &yes, sizeof(yes));
    auto client = std::make_unique<Client>();
    client->fd = fd;
    client->wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    client->peer = PeerName(peer);
    client->last_enqueue_ns = NowNs();
    Client* raw = client.get();
    {
      std::lock_guard<std::mutex> lock(clients_mutex_);
      client->id = next_client_id_++;
      // Tips are sent on connect, before any frame, then again at least every tip_interval_s.
      const std::string tips = messages_.TipTransforms(1);
      if (!tips.empty())
        client->queue.push_back({std::make_shared<const std::string>(tips), false, 0, {}});
      client->last_tips = SteadyClock::now();
      clients_.push_back(std::move(client));
    }
    ++accepted_;
    spdlog::info("OpenIGTLink: client {} connected from {}", raw->id, raw->peer);
    raw->thread = std::thread([this, raw] { ClientLoop(*raw); });
  }
}

void OpenIGTLinkServer::RefuseClient(int fd, const std::string& peer) {
  ++refused_;
  const std::string why = "NIRTracker serves at most " + std::to_string(options_.max_clients) +
                          " clients (--max-clients); this connection is closed";
  spdlog::warn("OpenIGTLink: refusing {}: {} clients already connected", peer, options_.max_clients);
  // A header-v1 STATUS BUSY fits any socket buffer; the socket is non-blocking, so a client that
  // reads nothing cannot hold the accept thread.
  const std::string status = TrackerMessages::Status(6 /* igtl::StatusMessage::STATUS_BUSY */, why, 1, "TooManyClients");
  [[maybe_unused]] ssize_t n = ::send(fd, status.data(), status.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(fd, SHUT_WR);
  // Closing with unread bytes (Slicer greets at once) would reset the connection and could discard
  // the STATUS before the client reads it: take what has arrived first.
  char sink[4096];
  while (::recv(fd, sink, sizeof(sink), MSG_DONTWAIT) > 0) {
  }
  ::close(fd);
}

void OpenIGTLinkServer::Enqueue(Client& client, std::shared_ptr<const std::string> bytes,
                                bool is_frame, std::int64_t frame_index,
                                SteadyClock::time_point available) {
  {
    std::lock_guard<std::mutex> lock(client.mutex);
    if (is_frame) {
      // Bounded: drop the oldest queued frame (the one being written has left the queue already).
      std::size_t frames = 0;
      for (const auto& b : client.queue) frames += b.is_frame;
      if (frames >= options_.client_queue_frames) {
        for (auto it = client.queue.begin(); it != client.queue.end(); ++it) {
          if (it->is_frame) {
            client.queue.erase(it);
            ++dropped_;
            break;
          }
        }
      }
      ++queued_;
    }
    client.queue.push_back({std::move(bytes), is_frame, frame_index, available});
  }
  client.last_enqueue_ns = NowNs();
  if (is_frame && client.write_mutex.try_lock()) {
    // Write now from the publishing thread (non-blocking): no thread wake-up between the frame and
    // its bytes. Whatever the socket does not take is left to the client thread.
    const bool would_block = WritePending(client);
    bool left = static_cast<bool>(client.in_flight.bytes) || would_block || client.write_failed;
    client.write_mutex.unlock();
    if (!left) return;
  }
  Wake(client.wake_fd);
}

void OpenIGTLinkServer::Publish(const TrackedFrame& frame, std::int64_t frame_index,
                                SteadyClock::time_point available) {
  ++published_;
  last_frame_timestamp_ = frame.timestamp;
  last_publish_ns_ = NowNs();
  const std::uint64_t seq = ++publish_seq_;
  const auto now = SteadyClock::now();
  {
    std::lock_guard<std::mutex> lock(latest_mutex_);
    latest_frame_ = frame;
    latest_published_ = now;
  }
  std::shared_ptr<const std::string> by_version[3];
  std::shared_ptr<const std::string> tdata_by_version[3];
  std::string tips_by_version[3];
  const auto tip_interval = std::chrono::duration<double>(options_.tip_interval_s);
  std::lock_guard<std::mutex> lock(clients_mutex_);
  for (auto& c : clients_) {
    if (c->finished) continue;
    const int v = c->header_version.load();
    if (!by_version[v])
      by_version[v] = std::make_shared<const std::string>(
          messages_.FrameTransforms(frame, v, static_cast<std::uint32_t>(seq), options_.send_invalid));
    std::shared_ptr<const std::string> bytes = by_version[v];
    if (c->tdata_requested) {
      if (now - c->last_tdata >= std::chrono::milliseconds(c->tdata_resolution_ms.load())) {
        c->last_tdata = now;
        if (!tdata_by_version[v])
          tdata_by_version[v] =
              std::make_shared<const std::string>(messages_.TrackingData(frame, v, options_.send_invalid));
        bytes = std::make_shared<const std::string>(*bytes + *tdata_by_version[v]);
      }
    }
    // PlusServer sends every configured transform every frame; tips at least every tip_interval_s.
    if (!messages_.tip_names().empty() && now - c->last_tips >= tip_interval) {
      c->last_tips = now;
      if (tips_by_version[v].empty()) tips_by_version[v] = messages_.TipTransforms(v);
      bytes = std::make_shared<const std::string>(*bytes + tips_by_version[v]);
    }
    if (bytes->empty()) continue;  // v1 client, nothing visible
    Enqueue(*c, std::move(bytes), true, frame_index, available);
  }
}

void OpenIGTLinkServer::SetStatusText(const std::string& text) {
  std::lock_guard<std::mutex> lock(status_mutex_);
  status_text_ = text;
}

void OpenIGTLinkServer::BroadcastStatus(int code, const std::string& text, const std::string& error_name) {
  SetStatusText(text);
  std::shared_ptr<const std::string> by_version[3];
  std::lock_guard<std::mutex> lock(clients_mutex_);
  for (auto& c : clients_) {
    if (c->finished) continue;
    const int v = std::clamp(c->header_version.load(), 1, 2);
    if (!by_version[v]) by_version[v] = std::make_shared<const std::string>(TrackerMessages::Status(code, text, v, error_name));
    Enqueue(*c, by_version[v], false, 0, {});
  }
}

void OpenIGTLinkServer::SetFrameWrittenObserver(std::function<void(const FrameWritten&)> observer) {
  observer_ = std::move(observer);
}

std::size_t OpenIGTLinkServer::client_count() const {
  std::lock_guard<std::mutex> lock(clients_mutex_);
  std::size_t n = 0;
  for (const auto& c : clients_) n += !c->finished;
  return n;
}

ServerStats OpenIGTLinkServer::stats() const {
  ServerStats s;
  s.clients_connected = client_count();
  s.clients_accepted = accepted_;
  s.clients_rejected_garbage = garbage_;
  s.clients_rejected_stalled = stalled_;
  s.clients_refused = refused_;
  s.commands_answered = commands_;
  s.frames_published = published_;
  s.frames_queued = queued_;
  s.frames_written = written_;
  s.frames_dropped = dropped_;
  s.bytes_written = bytes_;
  return s;
}

// Parses every complete message in the inbox. False (with a reason) when the client must go.
bool OpenIGTLinkServer::HandleIncoming(Client& client, std::string& reason) {
  std::size_t offset = 0;
  const auto* data = reinterpret_cast<const std::uint8_t*>(client.inbox.data());
  while (client.inbox.size() - offset >= igtl2::kHeaderSize) {
    const igtl2::MessageHeader header = igtl2::ParseHeader(data + offset);
    reason = igtl2::CheckHeader(header, options_.max_body_bytes);
    if (!reason.empty()) return false;
    if (client.inbox.size() - offset - igtl2::kHeaderSize < header.body_size) break;  // wait for the rest
    const std::uint8_t* body = data + offset + igtl2::kHeaderSize;
    const std::size_t body_size = static_cast<std::size_t>(header.body_size);
    if (igtl2::Crc64(body, body_size) != header.crc) {
      reason = "CRC mismatch in a " + header.type + " message";
      return false;
    }
    igtl2::ParsedBody parsed;
    try {
      parsed = igtl2::ParseBody(header.version, body, body_size);
    } catch (const igtl2::ProtocolError& e) {
      reason = e.what();
      return false;
    }
    offset += igtl2::kHeaderSize + body_size;

    // The highest header version the client has sent is the one it is answered with (PlusServer).
    const int version = std::min<int>(header.version, options_.max_header_version);
    if (version > client.header_version) {
      client.header_version = version;
      spdlog::info("OpenIGTLink: client {} speaks header v{}", client.id, version);
      const std::string tips = messages_.TipTransforms(version);
      if (!tips.empty()) Enqueue(client, std::make_shared<const std::string>(tips), false, 0, {});
    }
    const int v = client.header_version;
    if (header.type == "STT_TDATA") {
      client.tdata_resolution_ms = TrackingResolutionMs(header, parsed);
      client.last_tdata = {};
      client.tdata_requested = true;
      Enqueue(client, std::make_shared<const std::string>(TrackerMessages::TrackingDataReply(0, v)), false, 0, {});
    } else if (header.type == "STP_TDATA") {
      client.tdata_requested = false;
      Enqueue(client, std::make_shared<const std::string>(TrackerMessages::TrackingDataReply(0, v)), false, 0, {});
    } else if (header.type == "GET_STATUS") {
      std::string text;
      {
        std::lock_guard<std::mutex> lock(status_mutex_);
        text = status_text_;
      }
      Enqueue(client, std::make_shared<const std::string>(TrackerMessages::Status(1, text, v)), false, 0, {});
    } else if (header.type == "COMMAND" ||
               (header.type == "STRING" && IsCommandDeviceName(header.device_name))) {
      std::string reply, why;
      std::optional<PlusCommand> command;
      if (header.type == "COMMAND") {
        command = ParseCommandMessage(parsed.content, parsed.content_size, header.device_name, why);
      } else if (auto text = ParseStringContent(parsed.content, parsed.content_size)) {
        command = ParseStringCommand(header.device_name, *text);
        if (!command) reply = MalformedCommandReply(v, UtcNow());
      } else {
        why = "STRING content does not fit its length";
      }
      if (command) {
        const CommandResult result = Execute(*command, v);
        spdlog::info("OpenIGTLink: client {} command {} ({}): {} {}", client.id, command->name.empty() ? "?" : command->name,
                     command->id, result.success ? "SUCCESS" : "FAIL", result.success ? result.message : result.error);
        reply = CommandReply(*command, result, v, UtcNow());
      } else if (reply.empty()) {
        spdlog::warn("OpenIGTLink: client {} sent a malformed {} ({}); ignored", client.id, header.type, why);
      }
      if (!reply.empty()) {
        ++commands_;
        Enqueue(client, std::make_shared<const std::string>(std::move(reply)), false, 0, {});
      }
    }
    // Anything else that is well-formed (STATUS, GET_CAPABIL, ...) is accepted and ignored.
  }
  client.inbox.erase(0, offset);
  return true;
}

// With client.write_mutex held: sends the batch in flight, then queued ones, until the socket would
// block (returns true) or nothing is left (false). A send error sets write_failed.
bool OpenIGTLinkServer::WritePending(Client& client) {
  if (client.write_failed || client.fd < 0) return false;
  while (true) {
    if (!client.in_flight.bytes) {
      std::lock_guard<std::mutex> lock(client.mutex);
      if (client.queue.empty()) return false;
      client.in_flight = std::move(client.queue.front());
      client.queue.pop_front();
      client.in_flight_sent = 0;
    }
    const std::string& bytes = *client.in_flight.bytes;
    const ssize_t n = ::send(client.fd, bytes.data() + client.in_flight_sent, bytes.size() - client.in_flight_sent,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      if (errno == EINTR) continue;
      client.write_error = std::string("send failed: ") + std::strerror(errno);
      client.write_failed = true;
      return false;
    }
    client.in_flight_sent += static_cast<std::size_t>(n);
    bytes_ += static_cast<std::uint64_t>(n);
    client.last_progress = SteadyClock::now();
    if (client.in_flight_sent == bytes.size()) {
      if (client.in_flight.is_frame) {
        ++written_;
        if (observer_)
          observer_({client.in_flight.frame_index, client.in_flight.available, client.last_progress, client.id});
      }
      client.in_flight = {};
    }
  }
}

void OpenIGTLinkServer::ClientLoop(Client& client) {
  std::string reason = "closed by the client";
  const auto keepalive = std::chrono::duration<double>(options_.keepalive_s);
  const auto stale_ns = static_cast<std::int64_t>(options_.stale_after_s * 1e9);
  char buffer[4096];

  while (!stopping_) {
    // Frames stopped arriving: with send_invalid, v2 clients are told that no tool is valid any more
    // (by default nothing is sent for an invalid tool, so silence says it).
    const std::uint64_t seq = publish_seq_;
    if (options_.send_invalid && client.header_version >= 2 && client.missing_sent_for_seq != seq &&
        NowNs() - last_publish_ns_.load() > stale_ns) {
      client.missing_sent_for_seq = seq;
      const std::string missing = messages_.MissingTransforms(UtcNow(), 2);
      if (!missing.empty()) Enqueue(client, std::make_shared<const std::string>(missing), false, 0, {});
    }
    // Keep-alive when idle.
    if (NowNs() - client.last_enqueue_ns.load() > keepalive.count() * 1e9) {
      std::lock_guard<std::mutex> lock(client.mutex);
      if (client.queue.empty() && !client.in_flight.bytes) {
        std::string text;
        {
          std::lock_guard<std::mutex> status_lock(status_mutex_);
          text = status_text_;
        }
        client.queue.push_back(
            {std::make_shared<const std::string>(TrackerMessages::Status(1, text, client.header_version)),
             false, 0, {}});
        client.last_enqueue_ns = NowNs();
      }
    }
    // Write as much as the socket takes.
    bool would_block = false, pending = false;
    {
      std::lock_guard<std::mutex> write_lock(client.write_mutex);
      would_block = WritePending(client);
      pending = static_cast<bool>(client.in_flight.bytes);
      if (!pending) {
        std::lock_guard<std::mutex> lock(client.mutex);
        pending = !client.queue.empty();
      }
      if (!pending) client.last_progress = SteadyClock::now();  // a stall is counted from here
      if (client.write_failed) {
        reason = client.write_error;
        break;
      }
      if (pending && SteadyClock::now() - client.last_progress > std::chrono::duration<double>(options_.stall_timeout_s)) {
        reason = "stalled: took no data for " + std::to_string(options_.stall_timeout_s) + " s";
        ++stalled_;
        break;
      }
    }
    if (pending && !would_block) continue;  // more to write right away

    pollfd fds[2] = {{client.fd, static_cast<short>(POLLIN | (pending ? POLLOUT : 0)), 0},
                     {client.wake_fd, POLLIN, 0}};
    const int timeout_ms = static_cast<int>(std::max(1.0, std::min(options_.keepalive_s, options_.stale_after_s) * 500));
    if (::poll(fds, 2, timeout_ms) < 0 && errno != EINTR) break;
    if (fds[1].revents & POLLIN) Drain(client.wake_fd);
    if (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      const ssize_t n = ::recv(client.fd, buffer, sizeof(buffer), MSG_DONTWAIT);
      if (n == 0) {
        break;  // orderly close
      } else if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
          reason = std::string("receive failed: ") + std::strerror(errno);
          break;
        }
      } else {
        client.inbox.append(buffer, static_cast<std::size_t>(n));
        std::string why;
        if (!HandleIncoming(client, why)) {
          reason = "sent data that is not OpenIGTLink (" + why + ")";
          ++garbage_;
          spdlog::warn("OpenIGTLink: client {} ({}) disconnected: {}", client.id, client.peer, reason);
          reason.clear();
          break;
        }
      }
    }
  }
  if (stopping_) reason = "server stopping";
  if (!reason.empty()) spdlog::info("OpenIGTLink: client {} ({}) disconnected: {}", client.id, client.peer, reason);
  std::lock_guard<std::mutex> write_lock(client.write_mutex);  // no direct write races the close
  client.finished = true;
  ::shutdown(client.fd, SHUT_RDWR);
  ::close(client.fd);
  client.fd = -1;
}

// ---- Commands (PlusLib src/PlusServer/vtkPlusCommandProcessor.cxx and src/PlusServer/Commands/) ----

namespace {

std::string Attribute(const PlusCommand& command, const std::string& key) {
  auto it = command.attributes.find(key);
  return it == command.attributes.end() ? "" : it->second;
}

CommandResult Fail(const std::string& message, const std::string& error) {
  CommandResult r;
  r.success = false;
  r.message = message;
  r.error = error;
  return r;
}

CommandResult Succeed(const std::string& message, std::map<std::string, std::string> parameters = {}) {
  CommandResult r;
  r.success = true;
  r.message = message;
  r.parameters = std::move(parameters);
  return r;
}

// vtkPlusGetTransformCommand::Execute: 16 values, row by row, as an ostream writes doubles.
std::string MatrixText(const Eigen::Isometry3d& m) {
  std::ostringstream out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      out << m.matrix()(i, j);
      if (i * j < 9) out << " ";
    }
  return out.str();
}

}  // namespace

CommandResult OpenIGTLinkServer::Execute(const PlusCommand& command, int header_version) {
  const std::string& name = command.name;
  std::vector<std::string> devices = {kTrackerDeviceName};
  if (recorder_) devices.push_back(kCaptureDeviceId);
  // vtkPlusRequestIdsCommand::Execute.
  if (name == "RequestChannelIds" || name == "RequestDeviceIds") {
    std::vector<std::string> ids;
    if (name == "RequestChannelIds") {
      ids = {kTrackerChannelId};
    } else {
      const std::string type = Attribute(command, "DeviceType");
      if (type.empty()) ids = devices;
      else if (type == "VirtualCapture") ids = recorder_ ? std::vector<std::string>{kCaptureDeviceId} : std::vector<std::string>{};
      else if (type == kTrackerDeviceName) ids = {kTrackerDeviceName};
      else return Fail("Command failed, see error message.", "Unknown device type requested.");
    }
    std::string joined;
    std::map<std::string, std::string> parameters;
    for (const auto& id : ids) {
      joined += (joined.empty() ? "" : ",") + id;
      parameters[id] = id;
    }
    const std::string message =
        header_version <= 2 ? joined
                            : "Found: " + std::to_string(ids.size()) + " parameter" + (ids.size() > 1 ? "s." : ".");
    return Succeed(message, parameters);
  }
  if (name == "RequestDeviceChannelIds") {
    const std::string id = Attribute(command, "DeviceId");
    if (id == kTrackerDeviceName) return Succeed(std::string(kTrackerChannelId) + ",");
    if (recorder_ && id == kCaptureDeviceId) return Succeed("");  // a VirtualCapture has no output channel
    return Fail("Command failed, see error message.", "Device with id: " + id + " not found.");
  }
  if (name == "GetTransform") return GetTransform(command);
  if (name == "StartRecording" || name == "StopRecording") return Recording(command);
  if (auto extra = extra_commands_.find(name); extra != extra_commands_.end()) return extra->second(command);
  // vtkPlusCommandProcessor::QueueCommand, command not created.
  return Fail("Error attempting to process command.", "Unknown command type requested.");
}

void OpenIGTLinkServer::AddCommand(const std::string& name, CommandHandler handler) {
  static const char* const kPlusCommands[] = {"RequestChannelIds", "RequestDeviceIds", "RequestDeviceChannelIds",
                                               "GetTransform",      "StartRecording",   "StopRecording"};
  for (const char* plus : kPlusCommands)
    if (name == plus) throw std::invalid_argument("command " + name + " is PlusServer's own");
  if (name.empty() || !handler) throw std::invalid_argument("a command needs a name and a handler");
  extra_commands_[name] = std::move(handler);
}

CommandResult OpenIGTLinkServer::GetTransform(const PlusCommand& command) {
  const std::string transform = Attribute(command, "TransformName");
  const std::string base = "GetTransform (" + (transform.empty() ? std::string("undefined") : transform) + ")";
  const char* failed = "Command failed. See error message.";
  Eigen::Isometry3d value;
  bool persistent = false;
  if (auto tip = messages_.TipTransform(transform)) {
    value = *tip;
    persistent = true;  // a tool definition's tip, as PLUS's persistent calibration transforms
  } else if (auto tool = messages_.ToolOfTransform(transform)) {
    std::optional<TrackedFrame> frame;
    SteadyClock::time_point published;
    {
      std::lock_guard<std::mutex> lock(latest_mutex_);
      frame = latest_frame_;
      published = latest_published_;
    }
    // Never a stale or invalid pose as a value: PLUS would return the matrix whatever its status.
    TransformStatus status = TransformStatus::kMissing;
    if (frame && SteadyClock::now() - published <= std::chrono::duration<double>(options_.stale_after_s))
      status = messages_.StatusOf(*frame, *tool);
    if (status != TransformStatus::kOk)
      return Fail(failed, base + " Failed. Transform is not valid (" + ToString(status) + ").");
    for (const auto& pose : frame->tools)
      if (pose.name == *tool) value = pose.tracker_from_tool;
  } else {
    return Fail(failed, base + " Failed. Transform not found.");
  }
  const std::string values = MatrixText(value);
  const std::string persistent_text = persistent ? "true" : "false";
  if (!command.respond_with_command_message)
    return Succeed(base + "<name=\"" + transform + "\" value=\"" + values + "\" persistent=\"" + persistent_text +
                   "\" date=\"\" error=\"0\"/>");
  return Succeed(base + " Command successful.",
                 {{transform, values}, {"persistent", persistent_text}, {"date", ""}, {"error", "0"}});
}

CommandResult OpenIGTLinkServer::Recording(const PlusCommand& command) {
  // vtkPlusStartStopRecordingCommand::Execute; the one capture device records the tracker's channel.
  const std::string& name = command.name;
  const char* failed = "Command failed. See error message.";
  const std::string device = Attribute(command, "CaptureDeviceId");
  const std::string channel = Attribute(command, "ChannelId");
  const bool found = recorder_ && (device.empty() || device == kCaptureDeviceId) &&
                     (!device.empty() || channel.empty() || channel == kTrackerChannelId);
  if (!found)
    return Fail(failed, "VirtualCapture has not been found (" +
                            (!device.empty() ? device : !channel.empty() ? channel : std::string("auto-detect")) +
                            "), " + name + (recorder_ ? "" : " (nirtrack serve runs without --recordings)"));
  const std::string base = std::string("VirtualCapture (") + kCaptureDeviceId + ") " + name + " ";
  const std::string file = Attribute(command, "OutputFilename");
  if (name == "StartRecording") {
    if (recorder_->recording()) return Fail(failed, base + "Recording to file is already in progress.");
    try {
      recorder_->Start(file);
    } catch (const RecordingError& e) {
      return Fail(failed, base + "Failed to open file " + (file.empty() ? "(undefined)" : file) + ". " + e.what());
    }
    return Succeed(base + "successful.");
  }
  if (!recorder_->recording() || recorder_->frames_accepted() == 0)
    return Fail(failed, base + "No frames to record.");
  RecordingSummary summary;
  try {
    summary = recorder_->Stop();
  } catch (const RecordingError& e) {
    return Fail(failed, base + "Failed to finalize file: " + e.what());
  }
  if (!summary.error.empty())  // the frames before the error stay a readable recording; the rest are lost
    return Fail(failed, base + "Failed to finalize file: " + summary.folder + " (" + summary.error + "); " +
                            std::to_string(summary.frames_written) + " frames written, " +
                            std::to_string(summary.frames_dropped) + " lost");
  return Succeed(base + "Recording " + std::to_string(summary.frames_written) + " frames successful to file " +
                     summary.folder,
                 {{"FramesDropped", std::to_string(summary.frames_dropped)}});
}

}  // namespace nir
