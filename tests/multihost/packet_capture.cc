#include "tests/multihost/packet_capture.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <future>
#include <stdexcept>
#include <string_view>

namespace unthrottle::multihost {
namespace {

// A raw socket bound to `interface`, opened from a thread that entered `netns`: the socket
// stays in that namespace whichever thread reads it. Returns the socket or an error text.
int OpenInNamespace(const std::string& netns, const std::string& interface, std::string* error) {
  const std::string path = "/var/run/netns/" + netns;
  const int ns = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (ns < 0) {
    *error = path + ": " + strerror(errno);
    return -1;
  }
  // Only this thread changes namespace.
  const bool entered = setns(ns, CLONE_NEWNET) == 0;
  close(ns);
  if (!entered) {
    *error = "setns " + netns + ": " + strerror(errno);
    return -1;
  }
  const int fd = socket(AF_PACKET, SOCK_RAW | SOCK_CLOEXEC, htons(ETH_P_ALL));
  if (fd < 0) {
    *error = std::string("AF_PACKET socket: ") + strerror(errno);
    return -1;
  }
  sockaddr_ll address{};
  address.sll_family = AF_PACKET;
  address.sll_protocol = htons(ETH_P_ALL);
  address.sll_ifindex = static_cast<int>(if_nametoindex(interface.c_str()));
  if (address.sll_ifindex == 0 ||
      bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0) {
    *error = "bind to " + interface + " in " + netns + ": " + strerror(errno);
    close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

PacketCapture::PacketCapture(const std::string& netns, const std::string& interface) {
  std::promise<int> opened;
  std::future<int> socket = opened.get_future();
  std::string error;  // written before the promise is kept, read after
  thread_ = std::thread([this, netns, interface, &error, opened = std::move(opened)]() mutable {
    const int fd = OpenInNamespace(netns, interface, &error);
    opened.set_value(fd);
    if (fd >= 0) Loop(fd);
  });
  if (socket.get() < 0) {
    thread_.join();
    throw std::runtime_error("packet capture: " + error);
  }
}

PacketCapture::~PacketCapture() { Stop(); }

void PacketCapture::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void PacketCapture::Loop(int fd) {
  std::string frame(1 << 16, '\0');
  while (!stop_) {
    pollfd descriptor{fd, POLLIN, 0};
    if (poll(&descriptor, 1, 20) <= 0) continue;
    const ssize_t got = recv(fd, frame.data(), frame.size(), 0);
    if (got <= 0) continue;
    std::lock_guard<std::mutex> lock(mutex_);
    starts_.push_back(captured_.size());
    captured_.append(frame.data(), static_cast<size_t>(got));
  }
  close(fd);
}

uint64_t PacketCapture::frames() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return starts_.size();
}

uint64_t PacketCapture::bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return captured_.size();
}

bool PacketCapture::Contains(const std::string& needle) const {
  return FramesContaining(needle) > 0;
}

uint64_t PacketCapture::FramesContaining(const std::string& needle) const {
  std::lock_guard<std::mutex> lock(mutex_);
  uint64_t count = 0;
  for (size_t i = 0; i < starts_.size(); ++i) {
    const size_t end = i + 1 < starts_.size() ? starts_[i + 1] : captured_.size();
    const std::string_view frame(captured_.data() + starts_[i], end - starts_[i]);
    if (frame.find(needle) != std::string_view::npos) ++count;
  }
  return count;
}

}  // namespace unthrottle::multihost
