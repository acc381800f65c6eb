#pragma once
// The acting policy's weights inside a learner checkpoint file, read without the learner
// library (actors never link it): the checkpoint's "actor.*" parameters with the prefix
// dropped are exactly what the learner's ExportPolicy publishes, so an EigenPolicy built
// from them acts as the evaluator does on that learner's snapshot.

#include <string>

#include "unthrottle/checkpoint.pb.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::drive {

// Reads a ckpt::Checkpoint protobuf file. Throws std::runtime_error naming the path when it
// is missing or does not parse.
ckpt::Checkpoint ReadLearnerCheckpoint(const std::string& path);

// The actor's tensors ("actor.hidden.0.weight" -> "hidden.0.weight", ...), obs_dim, act_dim
// and version = updates. Throws std::invalid_argument when the checkpoint has no actor tensor.
msg::PolicyWeights ActorWeights(const ckpt::Checkpoint& checkpoint);

}  // namespace unthrottle::drive
