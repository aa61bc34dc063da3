// What an OpenIGTLink client sends `nirtrack serve`: the input is written, over loopback TCP, to a real
// OpenIGTLinkServer (Streaming/openigtlink_server.h) serving the paper's tools, with one frame
// published meanwhile; then the client half-closes and reads until the server closes. Properties:
// the server answers every input by closing (garbage) or by finishing the exchange, within 5 s (no
// hang), and no client is left connected afterwards. First byte, bit 0: recompute CRCs (igtl_stream.h).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <thread>

#include "Streaming/openigtlink_server.h"
#include "fuzz_support.h"
#include "igtl_stream.h"

namespace {

nir::OpenIGTLinkServer& Server() {
  static nir::OpenIGTLinkServer* server = [] {
    nir::ServerOptions options;
    options.host = "127.0.0.1";
    options.port = 0;
    options.keepalive_s = 0.05;
    options.stale_after_s = 0.05;
    auto* s = new nir::OpenIGTLinkServer({nir::PaperTool('A'), nir::PaperTool('B'), nir::PaperTool('C')},
                                         std::nullopt, options);
    s->Start();
    return s;
  }();
  return *server;
}

nir::TrackedFrame OneFrame() {
  nir::TrackedFrame frame;
  frame.frame = "0001";
  frame.timestamp = 1.5;
  for (const char* name : {"ToolA", "ToolB", "ToolC"}) {
    nir::ToolPose pose;
    pose.name = name;
    pose.visible = std::string(name) != "ToolB";
    pose.tracker_from_tool.translation() << 10, 20, 1500;
    frame.tools.push_back(pose);
  }
  return frame;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static std::int64_t frame_index = 0;
  nir::OpenIGTLinkServer& server = Server();
  std::string stream(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 1) stream = nir::fuzz::FixCrcs(std::move(stream));

  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(server.port()));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    // libFuzzer's timeout alarm (SIGALRM) can interrupt connect; the connection then completes on its
    // own, and its outcome is read once the socket is writable.
    int error = errno;
    if (error == EINTR) {
      pollfd p{fd, POLLOUT, 0};
      while (::poll(&p, 1, 5000) < 0 && errno == EINTR) {
      }
      socklen_t length = sizeof error;
      ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length);
    }
    if (error != 0) nir::fuzz::Broken(std::string("cannot connect: ") + std::strerror(error));
  }
  std::size_t sent = 0;
  while (sent < stream.size()) {
    const ssize_t n = ::send(fd, stream.data() + sent, stream.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the server already dropped us as garbage
    sent += static_cast<std::size_t>(n);
  }
  server.Publish(OneFrame(), ++frame_index, nir::SteadyClock::now());
  ::shutdown(fd, SHUT_WR);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  char buffer[65536];
  while (true) {
    pollfd p{fd, POLLIN, 0};
    if (std::chrono::steady_clock::now() > deadline) nir::fuzz::Broken("the server did not close within 5 s");
    if (::poll(&p, 1, 100) <= 0) continue;
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // closed (or reset after garbage)
  }
  // Closed with a reset: an orderly close would leave this side's port in TIME_WAIT for a minute, and
  // at a thousand inputs a second the harness ran out of local ports ("cannot connect").
  const linger reset{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_LINGER, &reset, sizeof reset);
  ::close(fd);
  for (int i = 0; server.client_count() != 0; ++i) {
    if (i > 500) nir::fuzz::Broken("a client is still counted after its connection closed");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return 0;
}
