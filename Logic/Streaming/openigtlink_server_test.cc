// The server against a real peer: a client built from libopenigtlink 1.11 (igtl::ClientSocket and the
// library's message classes), plus raw sockets for garbage and stalled clients.
#include "Streaming/openigtlink_server.h"

#include "Streaming/igtl_header_v2.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <poll.h>
#include <thread>

namespace nir {
namespace {

using namespace std::chrono_literals;

std::vector<ToolDefinition> TestTools() {
  ToolDefinition a;
  a.name = "ToolA";
  a.markers = {{0, 0, 0}, {70, 0, 0}, {0, 70, 0}, {-40, 20, 0}};
  a.tip = Eigen::Vector3d(0, 214.14, -13.77);
  ToolDefinition b;
  b.name = "ToolB";
  b.markers = {{0, 0, 0}, {50, 0, 0}, {0, 90, 0}, {30, 30, 0}};
  return {a, b};
}

TrackedFrame Frame(double t, bool a_visible, bool b_visible) {
  TrackedFrame f;
  f.timestamp = t;
  ToolPose a;
  a.name = "ToolA";
  a.visible = a_visible;
  a.tracker_from_tool = Eigen::Translation3d(10 + t, 20, 1500) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  ToolPose b;
  b.name = "ToolB";
  b.visible = b_visible;
  b.tracker_from_tool = Eigen::Translation3d(-100, 5, 1400 + t) * Eigen::Isometry3d::Identity();
  f.tools = {a, b};
  return f;
}

struct Received {
  std::string type, device;
  igtl::Matrix4x4 matrix;
  std::vector<std::string> tdata_names;
  int rts_status = -1;
  int status_code = -1;
  double timestamp = 0;
};

// A client of the OpenIGTLink library, as any C++ application would write it.
class LibraryClient {
 public:
  explicit LibraryClient(int port) : socket_(igtl::ClientSocket::New()) {
    connected_ = socket_->ConnectToServer("127.0.0.1", port) == 0;
    socket_->SetReceiveTimeout(200);
  }
  bool connected() const { return connected_; }

  void Send(igtl::MessageBase::Pointer msg) {
    msg->Pack();
    socket_->Send(msg->GetPackPointer(), msg->GetPackSize());
  }

  // Next message within `timeout`, or nullopt.
  std::optional<Received> Next(std::chrono::milliseconds timeout = 2000ms) {
    auto header = igtl::MessageHeader::New();
    header->InitPack();
    if (!ReadFully(header->GetPackPointer(), header->GetPackSize(), timeout)) return std::nullopt;
    header->Unpack();
    Received r;
    r.type = header->GetDeviceType();
    r.device = header->GetDeviceName();
    igtl::TimeStamp::Pointer ts = igtl::TimeStamp::New();
    header->GetTimeStamp(ts);
    r.timestamp = ts->GetTimeStamp();
    igtl::MessageBase::Pointer body;
    if (r.type == "TRANSFORM") body = igtl::TransformMessage::New();
    else if (r.type == "TDATA") body = igtl::TrackingDataMessage::New();
    else if (r.type == "RTS_TDATA") body = igtl::RTSTrackingDataMessage::New();
    else if (r.type == "STATUS") body = igtl::StatusMessage::New();
    if (!body) {
      std::vector<char> skip(header->GetBodySizeToRead());
      ReadFully(skip.data(), skip.size(), timeout);
      return r;
    }
    body->SetMessageHeader(header);
    body->AllocatePack();
    if (!ReadFully(body->GetPackBodyPointer(), body->GetPackBodySize(), timeout)) return std::nullopt;
    EXPECT_TRUE(body->Unpack(1) & igtl::MessageHeader::UNPACK_BODY) << "CRC or body error in " << r.type;
    if (auto* t = dynamic_cast<igtl::TransformMessage*>(body.GetPointer())) t->GetMatrix(r.matrix);
    if (auto* td = dynamic_cast<igtl::TrackingDataMessage*>(body.GetPointer())) {
      for (int i = 0; i < td->GetNumberOfTrackingDataElements(); ++i) {
        igtl::TrackingDataElement::Pointer e;
        td->GetTrackingDataElement(i, e);
        r.tdata_names.push_back(e->GetName());
      }
    }
    if (auto* rts = dynamic_cast<igtl::RTSTrackingDataMessage*>(body.GetPointer())) r.rts_status = rts->GetStatus();
    if (auto* st = dynamic_cast<igtl::StatusMessage*>(body.GetPointer())) r.status_code = st->GetCode();
    return r;
  }

  // Messages until one of `type` arrives (returned), skipping others.
  std::optional<Received> NextOfType(const std::string& type, std::chrono::milliseconds timeout = 3000ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto r = Next(timeout);
      if (!r) return std::nullopt;
      if (r->type == type) return r;
    }
    return std::nullopt;
  }

 private:
  bool ReadFully(void* data, std::size_t size, std::chrono::milliseconds timeout) {
    auto* p = static_cast<char*>(data);
    std::size_t got = 0;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (got < size) {
      const int n = socket_->Receive(p + got, static_cast<int>(size - got));
      if (n > 0) got += static_cast<std::size_t>(n);
      else if (n == 0) return false;
      if (std::chrono::steady_clock::now() > deadline) return false;
    }
    return true;
  }
  igtl::ClientSocket::Pointer socket_;
  bool connected_ = false;
};

ServerOptions TestOptions() {
  ServerOptions o;
  o.port = 0;
  o.keepalive_s = 0.2;
  return o;
}

void WaitForClients(const OpenIGTLinkServer& server, std::size_t n) {
  // One read decides: the count can change between the loop's read and a second one.
  std::size_t count = server.client_count();
  for (int i = 0; i < 300 && count != n; ++i) {
    std::this_thread::sleep_for(10ms);
    count = server.client_count();
  }
  ASSERT_EQ(count, n);
}

TEST(OpenIGTLinkServer, LibraryClientReceivesTipsThenTransformsOfVisibleTools) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  ASSERT_GT(server.port(), 0);
  LibraryClient client(server.port());
  ASSERT_TRUE(client.connected());
  WaitForClients(server, 1);

  auto tip = client.NextOfType("TRANSFORM");
  ASSERT_TRUE(tip);
  EXPECT_EQ(tip->device, "ToolATipToToolA");
  EXPECT_FLOAT_EQ(tip->matrix[1][3], 214.14f);
  EXPECT_FLOAT_EQ(tip->matrix[2][3], -13.77f);
  EXPECT_FLOAT_EQ(tip->matrix[0][0], 1.0f);

  // ToolB not visible: a header-v1 client does not get it at all.
  server.Publish(Frame(3.5, true, false), 0, SteadyClock::now());
  auto a = client.NextOfType("TRANSFORM");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->device, "ToolAToTracker");
  EXPECT_NEAR(a->timestamp, 3.5, 1e-6);
  const Eigen::Isometry3d expected = Frame(3.5, true, false).tools[0].tracker_from_tool;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(a->matrix[r][c], expected.matrix()(r, c), 1e-4);
  server.Publish(Frame(4.0, true, true), 1, SteadyClock::now());
  std::map<std::string, double> seen;
  for (int i = 0; i < 2; ++i) {
    auto m = client.NextOfType("TRANSFORM");
    ASSERT_TRUE(m);
    seen[m->device] = m->matrix[2][3];
  }
  EXPECT_NEAR(seen.at("ToolAToTracker"), 1500, 1e-3);
  EXPECT_NEAR(seen.at("ToolBToTracker"), 1404, 1e-3);
  server.Stop();
}

TEST(OpenIGTLinkServer, TipTransformCarriesTheSpinCalibratedOrientation) {
  std::vector<ToolDefinition> tools = TestTools();
  // A tip frame turned 90 degrees about the tool's X axis (tip -Z along the shaft), as a spin
  // calibration writes it into the tool file.
  const Eigen::Matrix3d tool_from_tip_rotation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  tools[0].tip_orientation = tool_from_tip_rotation;
  OpenIGTLinkServer server(tools, std::nullopt, TestOptions());
  server.Start();
  LibraryClient client(server.port());
  ASSERT_TRUE(client.connected());
  WaitForClients(server, 1);
  auto tip = client.NextOfType("TRANSFORM");
  ASSERT_TRUE(tip);
  EXPECT_EQ(tip->device, "ToolATipToToolA");
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(tip->matrix[r][c], tool_from_tip_rotation(r, c), 1e-6) << r << "," << c;
  EXPECT_FLOAT_EQ(tip->matrix[1][3], 214.14f);
  server.Stop();
}

TEST(OpenIGTLinkServer, TrackingDataOnlyBetweenStartAndStop) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  LibraryClient client(server.port());
  WaitForClients(server, 1);

  server.Publish(Frame(1, true, true), 0, SteadyClock::now());
  // Before STT_TDATA: transforms, but no TDATA.
  for (int i = 0; i < 3; ++i) {
    auto m = client.Next();
    ASSERT_TRUE(m);
    EXPECT_NE(m->type, "TDATA");
  }
  auto start = igtl::StartTrackingDataMessage::New();
  start->SetDeviceName("TestClient");
  start->SetResolution(0);
  start->SetCoordinateName("");
  client.Send(start.GetPointer());
  auto rts = client.NextOfType("RTS_TDATA");
  ASSERT_TRUE(rts);
  EXPECT_EQ(rts->rts_status, 0);
  server.Publish(Frame(2, true, false), 1, SteadyClock::now());
  auto td = client.NextOfType("TDATA");
  ASSERT_TRUE(td);
  EXPECT_EQ(td->tdata_names, std::vector<std::string>{"ToolAToTracker"});  // invisible not included
  server.Publish(Frame(3, true, true), 2, SteadyClock::now());
  td = client.NextOfType("TDATA");
  ASSERT_TRUE(td);
  EXPECT_EQ(td->tdata_names, (std::vector<std::string>{"ToolAToTracker", "ToolBToTracker"}));

  auto stop = igtl::StopTrackingDataMessage::New();
  stop->SetDeviceName("TestClient");
  client.Send(stop.GetPointer());
  ASSERT_TRUE(client.NextOfType("RTS_TDATA"));
  for (int f = 0; f < 5; ++f) server.Publish(Frame(4 + f, true, true), 3 + f, SteadyClock::now());
  int transforms = 0;
  while (auto m = client.Next(500ms)) {
    EXPECT_NE(m->type, "TDATA");
    if (m->type == "STATUS") break;  // keep-alive: the frames are all through
    transforms += m->type == "TRANSFORM";
  }
  EXPECT_EQ(transforms, 10);
}

TEST(OpenIGTLinkServer, KeepAliveStatusWhenIdleAndStatusOnRequest) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.SetStatusText("fps 0");
  server.Start();
  LibraryClient client(server.port());
  auto status = client.NextOfType("STATUS", 2000ms);
  ASSERT_TRUE(status);
  EXPECT_EQ(status->status_code, 1);
  auto get = igtl::GetStatusMessage::New();
  get->SetDeviceName("Q");
  client.Send(get.GetPointer());
  EXPECT_TRUE(client.NextOfType("STATUS", 1000ms));
}

int RawConnect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

TEST(OpenIGTLinkServer, GarbageClientIsDisconnectedOthersGoOn) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  LibraryClient good(server.port());
  const int bad = RawConnect(server.port());
  ASSERT_GE(bad, 0);
  WaitForClients(server, 2);
  const std::string garbage = "GET / HTTP/1.1\r\nHost: x\r\n\r\n" + std::string(64, '\x7f');
  ASSERT_EQ(::send(bad, garbage.data(), garbage.size(), MSG_NOSIGNAL), static_cast<ssize_t>(garbage.size()));
  WaitForClients(server, 1);
  EXPECT_EQ(server.stats().clients_rejected_garbage, 1u);
  // The server closed the bad socket: reading ends (after whatever was already queued to it).
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(bad, buf, sizeof(buf), 0)) > 0) {
  }
  EXPECT_EQ(n, 0);
  ::close(bad);
  server.Publish(Frame(1, true, true), 0, SteadyClock::now());
  auto m = good.NextOfType("TRANSFORM");
  ASSERT_TRUE(m);
  // A header with a bad CRC is garbage too.
  const int bad_crc = RawConnect(server.port());
  WaitForClients(server, 2);
  auto msg = igtl::StatusMessage::New();
  msg->SetDeviceName("X");
  msg->SetCode(1);
  msg->Pack();
  std::string bytes(static_cast<const char*>(msg->GetPackPointer()), msg->GetPackSize());
  bytes[60] ^= 0x55;  // a body byte
  ::send(bad_crc, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  WaitForClients(server, 1);
  EXPECT_EQ(server.stats().clients_rejected_garbage, 2u);
  ::close(bad_crc);
}

TEST(OpenIGTLinkServer, StalledClientDropsItsOldestFramesWithoutDelayingOthers) {
  ServerOptions options = TestOptions();
  options.client_queue_frames = 4;
  OpenIGTLinkServer server(TestTools(), std::nullopt, options);
  server.Start();
  const int stalled = RawConnect(server.port());  // never reads
  const int small = 4096;
  ::setsockopt(stalled, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  LibraryClient reader(server.port());
  WaitForClients(server, 2);
  // Enough frames to fill the stalled client's socket buffers and its queue many times over.
  const int frames = 20000;
  for (int i = 0; i < frames; ++i) server.Publish(Frame(i, true, true), i, SteadyClock::now());
  EXPECT_GT(server.stats().frames_dropped, 0u);
  // The reader still gets the newest frame.
  double last = -1;
  while (auto m = reader.Next(500ms)) {
    if (m->type == "TRANSFORM" && m->device == "ToolAToTracker") last = m->timestamp;
    if (last == frames - 1) break;
  }
  EXPECT_EQ(last, frames - 1);
  ::close(stalled);
}

TEST(OpenIGTLinkServer, ReconnectingClientIsServedAgain) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  for (int round = 0; round < 3; ++round) {
    {
      LibraryClient client(server.port());
      WaitForClients(server, 1);
      ASSERT_TRUE(client.NextOfType("TRANSFORM"));  // the tip
      server.Publish(Frame(round, true, false), round, SteadyClock::now());
      auto m = client.NextOfType("TRANSFORM");
      ASSERT_TRUE(m);
      EXPECT_EQ(m->device, "ToolAToTracker");
      EXPECT_NEAR(m->timestamp, round, 1e-6);
    }  // the client closes here
    // The server must see it leave before the next one comes, or the next round's count of one
    // could still be this client.
    WaitForClients(server, 0);
  }
  EXPECT_EQ(server.stats().clients_accepted, 3u);
}

TEST(OpenIGTLinkServer, PortInUseIsAClearError) {
  OpenIGTLinkServer first(TestTools(), std::nullopt, TestOptions());
  first.Start();
  ServerOptions options = TestOptions();
  options.port = first.port();
  OpenIGTLinkServer second(TestTools(), std::nullopt, options);
  try {
    second.Start();
    FAIL() << "bound a port in use";
  } catch (const ServerError& e) {
    EXPECT_NE(std::string(e.what()).find("already in use"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(first.port())), std::string::npos);
  }
}

TEST(OpenIGTLinkServer, BindsLoopbackByDefault) {
  EXPECT_EQ(ServerOptions{}.host, "127.0.0.1");
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  EXPECT_EQ(server.host(), "127.0.0.1");
}

TEST(OpenIGTLinkServer, RejectsDeviceNamesOverTwentyCharacters) {
  auto tools = TestTools();
  tools[1].name = "LongToolName";  // "LongToolNameToToolA" fits (19), "ToolAToLongToolName" too
  EXPECT_NO_THROW(OpenIGTLinkServer(tools, std::string("ToolA")));
  tools[0].name = "ToolAlpha12";
  EXPECT_THROW(OpenIGTLinkServer(tools, std::string("ToolAlpha12")), std::invalid_argument);  // 25 chars
  EXPECT_THROW(OpenIGTLinkServer(tools, std::string("Nope")), std::invalid_argument);
}

TEST(OpenIGTLinkServer, AnAddedCommandMayNotTakeAPlusServerCommandsName) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  const auto handler = [](const PlusCommand&) { return CommandResult{}; };
  EXPECT_THROW(server.AddCommand("GetTransform", handler), std::invalid_argument);
  EXPECT_THROW(server.AddCommand("StartRecording", handler), std::invalid_argument);
  EXPECT_THROW(server.AddCommand("", handler), std::invalid_argument);
  EXPECT_THROW(server.AddCommand("AcceptRig", nullptr), std::invalid_argument);
  EXPECT_NO_THROW(server.AddCommand("AcceptRig", handler));
}

// A raw-socket client that greets like Slicer's OpenIGTLinkIF (vtkMRMLIGTLConnectorNode.cxx: a STATUS
// with metadata, so header v2) and decodes every message with igtl_header_v2.
struct V2Message {
  igtl2::MessageHeader header;
  std::string content;
  igtl2::Metadata metadata;
};

class RawClient {
 public:
  explicit RawClient(int port) : fd_(RawConnect(port)) {}
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  void Send(const std::string& bytes) { ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL); }
  void Greet(int version) {
    auto status = igtl::StatusMessage::New();
    status->SetDeviceName("");
    status->SetCode(1);
    status->Pack();
    std::string bytes = igtl2::Encode(*status, 2, {{"dummy", "dummy"}});
    bytes[1] = static_cast<char>(version);  // a v3 header has the v2 layout (version field aside)
    ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  }
  // Next message, or nullopt on timeout / close.
  std::optional<V2Message> Next(std::chrono::milliseconds timeout = 2000ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (inbox_.size() >= igtl2::kHeaderSize) {
        V2Message m;
        m.header = igtl2::ParseHeader(reinterpret_cast<const std::uint8_t*>(inbox_.data()));
        if (inbox_.size() >= igtl2::kHeaderSize + m.header.body_size) {
          const auto* body = reinterpret_cast<const std::uint8_t*>(inbox_.data()) + igtl2::kHeaderSize;
          EXPECT_EQ(igtl2::Crc64(body, m.header.body_size), m.header.crc);
          const igtl2::ParsedBody parsed = igtl2::ParseBody(m.header.version, body, m.header.body_size);
          m.content.assign(reinterpret_cast<const char*>(parsed.content), parsed.content_size);
          m.metadata = parsed.metadata;
          inbox_.erase(0, igtl2::kHeaderSize + m.header.body_size);
          return m;
        }
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return std::nullopt;
      char buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n <= 0) {
        closed_ = true;
        return std::nullopt;
      }
      inbox_.append(buf, static_cast<std::size_t>(n));
    }
  }
  // Every message that arrives within `window` (keep-alives keep coming, so a fixed window).
  std::vector<V2Message> Drain(std::chrono::milliseconds window = 500ms) {
    std::vector<V2Message> all;
    const auto end = std::chrono::steady_clock::now() + window;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      auto m = Next(left);
      if (!m) break;
      all.push_back(*m);
    }
    return all;
  }
  bool closed() const { return closed_; }

 private:
  int fd_;
  std::string inbox_;
  bool closed_ = false;
};

TEST(OpenIGTLinkServer, InvalidToolsGetNoTransformByDefaultOnEveryHeaderVersion) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  RawClient v2(server.port());
  v2.Greet(2);
  WaitForClients(server, 1);
  std::this_thread::sleep_for(200ms);  // the greeting is read before the frame
  server.Publish(Frame(5, true, false), 0, SteadyClock::now());
  int tool_a = 0;
  for (const auto& m : v2.Drain()) {
    if (m.header.type != "TRANSFORM") continue;
    EXPECT_NE(m.header.device_name, "ToolBToTracker") << "an invalid tool was sent";
    if (m.header.device_name == "ToolAToTracker") {
      ++tool_a;
      EXPECT_EQ(m.header.version, 2);
      EXPECT_EQ(m.metadata, (igtl2::Metadata{{"TransformStatus", "OK"}, {"TransformValid", "1"}}));
    }
  }
  EXPECT_EQ(tool_a, 1);
}

TEST(OpenIGTLinkServer, SendInvalidGivesIdentityWithTransformValidZero) {
  ServerOptions options = TestOptions();
  options.send_invalid = true;
  OpenIGTLinkServer server(TestTools(), std::nullopt, options);
  server.Start();
  RawClient v2(server.port());
  v2.Greet(2);
  LibraryClient v1(server.port());
  WaitForClients(server, 2);
  std::this_thread::sleep_for(200ms);
  server.Publish(Frame(5, true, false), 0, SteadyClock::now());
  bool seen_b = false;
  for (const auto& m : v2.Drain()) {
    if (m.header.type != "TRANSFORM" || m.header.device_name != "ToolBToTracker") continue;
    // MISSING before the first frame (no current frame yet), then OUT_OF_VIEW in the frame.
    if (m.metadata == igtl2::Metadata{{"TransformStatus", "OUT_OF_VIEW"}, {"TransformValid", "0"}}) seen_b = true;
    else EXPECT_EQ(m.metadata, (igtl2::Metadata{{"TransformStatus", "MISSING"}, {"TransformValid", "0"}}));
    if (m.metadata[0].second == "MISSING") EXPECT_GT(m.header.timestamp >> 32, 1600000000u);  // UTC now, not 1970
    // TRANSFORM content: 12 big-endian floats (rotation columns, then translation): the identity.
    const float expected[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    ASSERT_EQ(m.content.size(), 48u);
    for (int i = 0; i < 12; ++i) {
      std::uint32_t bits = 0;
      for (int b = 0; b < 4; ++b) bits = (bits << 8) | static_cast<std::uint8_t>(m.content[4 * i + b]);
      float value;
      std::memcpy(&value, &bits, 4);
      EXPECT_EQ(value, expected[i]);
    }
  }
  EXPECT_TRUE(seen_b);
  // A header-v1 client cannot read validity: it never gets the invalid tool, even in this mode.
  const auto end = std::chrono::steady_clock::now() + 500ms;
  while (std::chrono::steady_clock::now() < end) {
    auto m = v1.Next(200ms);
    if (!m) break;
    EXPECT_NE(m->device, "ToolBToTracker");
  }
}

TEST(OpenIGTLinkServer, HeaderV3ClientIsServedAtV2AndKept) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  RawClient v3(server.port());
  v3.Greet(3);
  WaitForClients(server, 1);
  std::this_thread::sleep_for(200ms);
  server.Publish(Frame(1, true, true), 0, SteadyClock::now());
  const auto messages = v3.Drain();
  EXPECT_FALSE(v3.closed());
  EXPECT_EQ(server.client_count(), 1u);
  EXPECT_EQ(server.stats().clients_rejected_garbage, 0u);
  int frames = 0;
  for (const auto& m : messages)
    if (m.header.type == "TRANSFORM" && m.header.device_name == "ToolAToTracker") {
      EXPECT_EQ(m.header.version, 2);
      ++frames;
    }
  EXPECT_EQ(frames, 1);
}

TEST(OpenIGTLinkServer, TrackingDataIsNamedAndDescribedAsPlusServerDoes) {
  OpenIGTLinkServer server(TestTools(), std::nullopt, TestOptions());
  server.Start();
  RawClient v2(server.port());
  WaitForClients(server, 1);
  auto start = igtl::StartTrackingDataMessage::New();
  start->SetDeviceName("Client");
  start->SetResolution(0);
  start->SetCoordinateName("");
  start->Pack();
  v2.Send(igtl2::Encode(*start, 2, {{"dummy", "dummy"}}));
  std::optional<V2Message> rts;
  while ((rts = v2.Next()) && rts->header.type != "RTS_TDATA") {
  }
  ASSERT_TRUE(rts);
  server.Publish(Frame(2, true, false), 0, SteadyClock::now());
  std::optional<V2Message> td;
  for (const auto& m : v2.Drain())
    if (m.header.type == "TDATA") td = m;
  ASSERT_TRUE(td);
  // vtkPlusIgtlMessageCommon::PackTrackingDataMessage: named by its element count, <Name>Index and
  // <Name>Status per element; the invalid tool's status is there too.
  EXPECT_EQ(td->header.device_name, "TDATA_1Elem");
  EXPECT_EQ(td->metadata, (igtl2::Metadata{{"ToolAToTrackerIndex", "0"},
                                           {"ToolAToTrackerStatus", "OK"},
                                           {"ToolBToTrackerStatus", "OUT_OF_VIEW"}}));
  // One element (igtl_tdata.h: 70 bytes each): ToolA.
  ASSERT_EQ(td->content.size(), 70u);
  EXPECT_EQ(std::string(td->content.c_str()), "ToolAToTracker");
}

TEST(OpenIGTLinkServer, AClientOverTheLimitIsToldWhyAndClosedOthersAreServed) {
  ServerOptions options = TestOptions();
  options.max_clients = 2;
  OpenIGTLinkServer server(TestTools(), std::nullopt, options);
  server.Start();
  LibraryClient first(server.port());
  LibraryClient second(server.port());
  WaitForClients(server, 2);
  RawClient third(server.port());
  auto refusal = third.Next(2000ms);
  ASSERT_TRUE(refusal);
  EXPECT_EQ(refusal->header.type, "STATUS");
  // STATUS content: CODE uint16 | SUBCODE int64 | ERROR_NAME char[20] | STATUS_STRING.
  ASSERT_GT(refusal->content.size(), 30u);
  EXPECT_EQ(static_cast<std::uint8_t>(refusal->content[1]), 6);  // STATUS_BUSY
  EXPECT_EQ(std::string(refusal->content.c_str() + 10), "TooManyClients");
  EXPECT_NE(refusal->content.find("at most 2 clients"), std::string::npos);
  EXPECT_FALSE(third.Next(1000ms));
  EXPECT_TRUE(third.closed());
  EXPECT_EQ(server.stats().clients_refused, 1u);
  EXPECT_EQ(server.client_count(), 2u);
  server.Publish(Frame(1, true, true), 0, SteadyClock::now());
  auto m = first.NextOfType("TRANSFORM");
  ASSERT_TRUE(m);
  EXPECT_TRUE(second.NextOfType("TRANSFORM"));
}

}  // namespace
}  // namespace nir
