#pragma once
// The Cyclone DDS configuration of one run: the profile file (deploy/dds/<profile>.xml) with
// the run's discovery tag, network domain id and peers on top.

#include <filesystem>
#include <string>

#include "proto/wire/participant.h"

namespace unthrottle::wire {

// $UNTHROTTLE_DDS_DIR when set, otherwise the source tree's deploy/dds.
std::filesystem::path ProfileDirectory();

// The profile's file; throws WireError naming the profile and the folder if it is missing.
std::filesystem::path ProfilePath(const std::string& profile);

// Throws WireError unless the options make a usable participant: a run id of letters,
// digits, '.', '_', '-' (1 to 100 characters), a sender, peers without XML metacharacters, a
// domain id in [0, 230].
void CheckParticipantOptions(const ParticipantOptions& options);

// The configuration as Cyclone reads it (dds_create_domain, or CYCLONEDDS_URI for tools such
// as ddsperf): "file://<profile>,<Domain ...>tag, domain id, peers, batching</Domain>". Later
// parts override earlier ones. Write batching is on: a plain dds_write in such a domain is
// not sent until dds_write_flush (RawWriter does that). Checks the options first.
std::string DomainConfig(const ParticipantOptions& options);

}  // namespace unthrottle::wire
