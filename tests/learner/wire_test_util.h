#pragma once
// Participants for the learner tests that go over DDS (on the loopback profile): a run id
// of their own for each, so that tests of one binary, or binaries run side by side, never
// meet; and a learner with a peer for the tests of its channels.

#include <string>

#include "learner/learner_core.h"
#include "proto/wire/participant.h"
#include "tests/learner/learner_test_util.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::learner::testing {

// A run id of its own for each test and options on the loopback profile: the wire tests'.
using wire::testing::Options;
using wire::testing::UniqueRunId;

// The learner's participant and a peer role's, of a run of their own, and the learner's core
// with updates still to do (SmallTrainingRun: the replay is needed).
struct LearnerAndPeer {
  LearnerAndPeer(const std::string& tag, const std::string& peer_sender)
      : run_id(UniqueRunId(tag)),
        learner(Options(run_id, "learner")),
        peer(Options(run_id, peer_sender)) {}

  const std::string run_id;
  wire::Participant learner;
  wire::Participant peer;
  LearnerCore core{SmallTrainingRun(/*obs_dim=*/2, /*act_dim=*/1, /*batch_size=*/8),
                   /*repeat_requests=*/false};
};

}  // namespace unthrottle::learner::testing
