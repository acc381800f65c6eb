#pragma once
// Every frame that crosses one interface of a test namespace, read through a raw AF_PACKET
// socket opened inside that namespace (what tcpdump would see there), for the tests that
// check what the DDS profiles put on the wire.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace unthrottle::multihost {

class PacketCapture {
 public:
  // Starts capturing on `interface` of namespace `netns` (a name under /var/run/netns) on a
  // thread of its own. Throws std::runtime_error when the socket cannot be opened there.
  PacketCapture(const std::string& netns, const std::string& interface);
  // Stops capturing.
  ~PacketCapture();
  PacketCapture(const PacketCapture&) = delete;
  PacketCapture& operator=(const PacketCapture&) = delete;

  // Stops capturing (idempotent); what was captured stays readable.
  void Stop();
  // Frames and bytes captured so far.
  uint64_t frames() const;
  uint64_t bytes() const;
  // Whether `needle` occurs in one captured frame (a frame's bytes as sent, headers included).
  bool Contains(const std::string& needle) const;
  // How many captured frames contain `needle`.
  uint64_t FramesContaining(const std::string& needle) const;

 private:
  void Loop(int socket);

  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::string captured_;        // the frames, one after the other
  std::vector<size_t> starts_;  // where each frame begins in captured_
  std::thread thread_;
};

}  // namespace unthrottle::multihost
