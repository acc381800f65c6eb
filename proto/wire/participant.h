#pragma once
// One run's DDS participant: the domain, discovery tag and partition derived from the run id.
//
// Two participants with different run ids never see each other, not even in discovery: the
// domain is created with Cyclone's discovery tag set to the run id, and every reader and
// writer lives in the partition named after it.

#include <dds/dds.h>

#include <string>
#include <vector>

namespace unthrottle::wire {

struct ParticipantOptions {
  std::string run_id;
  // Who is sending (role and index, e.g. "actor/0"); stamped on every envelope.
  std::string sender;
  // deploy/dds/<profile>.xml: "loopback", "multihost", "secure", "shm".
  std::string profile = "loopback";
  // Unicast peers (multi-host profiles).
  std::vector<std::string> peers;
  int domain_id = 0;
};

class Participant {
 public:
  // Throws WireError naming what failed (profile file, domain creation).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const std::string& run_id() const { return options_.run_id; }
  const std::string& sender() const { return options_.sender; }
  dds_entity_t handle() const { return participant_; }

 private:
  ParticipantOptions options_;
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

}  // namespace unthrottle::wire
