#include "proto/wire/domain_config.h"

#include <cstdlib>

#include "proto/wire/error.h"

namespace unthrottle::wire {
namespace {

constexpr size_t kMaxRunIdLength = 100;
constexpr int kMaxDomainId = 230;

bool IsRunIdChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '-';
}

}  // namespace

std::filesystem::path ProfileDirectory() {
  if (const char* dir = std::getenv("UNTHROTTLE_DDS_DIR"); dir != nullptr && *dir != '\0')
    return dir;
  return UNTHROTTLE_DDS_PROFILE_DIR;
}

std::filesystem::path ProfilePath(const std::string& profile) {
  const std::filesystem::path dir = ProfileDirectory();
  const std::filesystem::path path = dir / (profile + ".xml");
  if (profile.empty() || profile.find('/') != std::string::npos ||
      !std::filesystem::is_regular_file(path)) {
    throw WireError("DDS profile \"" + profile + "\": no file " + path.string() +
                    " (profiles are deploy/dds/<profile>.xml; UNTHROTTLE_DDS_DIR overrides the "
                    "folder)");
  }
  return path;
}

void CheckParticipantOptions(const ParticipantOptions& options) {
  const std::string& run_id = options.run_id;
  if (run_id.empty() || run_id.size() > kMaxRunIdLength)
    throw WireError("run id \"" + run_id + "\": must have 1 to " + std::to_string(kMaxRunIdLength) +
                    " characters");
  for (char c : run_id) {
    if (!IsRunIdChar(c))
      throw WireError("run id \"" + run_id + "\": character '" + std::string(1, c) +
                      "' not allowed (letters, digits, '.', '_', '-')");
  }
  // Readers reject envelopes without a sender.
  if (options.sender.empty())
    throw WireError("run " + run_id + ": the participant needs a sender name (e.g. \"actor/0\")");
  for (const std::string& peer : options.peers) {
    if (peer.empty() || peer.find_first_of("<>&\"', ") != std::string::npos)
      throw WireError("DDS peer \"" + peer + "\": expected host or host:port");
  }
  if (options.domain_id < 0 || options.domain_id > kMaxDomainId)
    throw WireError("DDS domain id " + std::to_string(options.domain_id) + ": must be in [0, " +
                    std::to_string(kMaxDomainId) + "]");
}

std::string DomainConfig(const ParticipantOptions& options) {
  CheckParticipantOptions(options);
  const std::filesystem::path profile = ProfilePath(options.profile);
  // Cyclone splits its configuration list at commas.
  if (profile.string().find(',') != std::string::npos)
    throw WireError("DDS profile " + profile.string() + ": the path must not contain ','");
  std::string overlay = "<Domain id=\"any\"><Discovery>";
  overlay += "<Tag>" + options.run_id + "</Tag>";
  overlay += "<ExternalDomainId>" + std::to_string(options.domain_id) + "</ExternalDomainId>";
  if (!options.peers.empty()) {
    overlay += "<Peers>";
    for (const std::string& peer : options.peers) overlay += "<Peer address=\"" + peer + "\"/>";
    overlay += "</Peers>";
  }
  overlay += "</Discovery>";
  // Writes only queue their datagram; RawWriter flushes after each one it does not batch.
  overlay += "<Internal><WriteBatch>true</WriteBatch></Internal>";
  overlay += "</Domain>";
  return "file://" + profile.string() + "," + overlay;
}

}  // namespace unthrottle::wire
