#pragma once
// One run's DDS participant: the domain, discovery tag and partition derived from the run id.
//
// Two participants with different run ids never see each other, not even in discovery: the
// run's domain is created with Cyclone's discovery tag set to the run id (participants with
// another tag are ignored when they announce themselves), and every reader and writer lives
// in the partition named after it. Cyclone's configuration is per domain within a process, so
// each run gets its own in-process domain (allocated here, shared by all participants of that
// run in the process and deleted with the last of them); on the network all of them use
// `domain_id` (Cyclone's ExternalDomainId), so processes of one run find each other whichever
// in-process domains they were given.

#include <dds/dds.h>

#include <memory>
#include <string>
#include <vector>

#include "proto/wire/in_process_bus.h"
#include "proto/wire/topics.h"

namespace unthrottle::wire {

struct ParticipantOptions {
  // Names the partition and the discovery tag: letters, digits, '.', '_' and '-'.
  std::string run_id;
  // Who is sending (role and index, e.g. "actor/0"); stamped on every envelope and used as
  // the participant's DDS entity name.
  std::string sender;
  // deploy/dds/<profile>.xml: "loopback", "multihost", "secure", "shm". The folder is
  // deploy/dds of the source tree, or $UNTHROTTLE_DDS_DIR when that is set.
  std::string profile = "loopback";
  // Unicast peers ("host" or "host:port"), added to the profile's own.
  std::vector<std::string> peers;
  // The DDS domain on the network (port numbers derive from it), 0 to 230.
  int domain_id = 0;
  // Topics (by name) this participant's endpoints carry on the run's in-process bus instead
  // of DDS (in_process_bus.h): they meet only the endpoints of participants of the same run
  // in this process that name the topic too. Embedded mode names the run's pipeline topics
  // (kInProcessTopics, topics.h).
  std::vector<std::string> in_process_topics;
};

class Participant {
 public:
  // Throws WireError naming what failed (run id, profile file, domain creation).
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const std::string& run_id() const { return options_.run_id; }
  const std::string& sender() const { return options_.sender; }
  dds_entity_t handle() const { return participant_; }
  // The in-process domain this participant was created in (shared with the run's others).
  dds_domainid_t local_domain() const { return local_domain_; }
  // The run's in-process bus topic `topic` travels on, or null if it travels on DDS.
  InProcessTopic* InProcess(const TopicSpec& topic) const;

 private:
  ParticipantOptions options_;
  std::string domain_key_;
  dds_domainid_t local_domain_ = 0;
  dds_entity_t participant_ = 0;
  std::shared_ptr<InProcessBus> bus_;  // null unless options name in-process topics
};

}  // namespace unthrottle::wire
