#pragma once
// The DDS QoS of each TopicKind (topics.h says what each promises). Readers and writers of
// one topic get matching QoS; every publisher and subscriber lives in the run's partition.

#include <dds/dds.h>

#include <memory>
#include <string>

#include "proto/wire/topics.h"

namespace unthrottle::wire {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

// Reliable with `topic.max_blocking`; kLatestState: transient-local, keep-last 1 and a
// durability service of keep-last 1; kData: volatile, keep-all (keep-last `writer_depth` when
// that is set: then no reader holds the writer back). A keep-all writer is bounded
// by Cyclone's writer-history watermarks (bytes not yet acknowledged, Internal/Watermarks in
// the profile) and, through acknowledgements, by its readers' resource limits.
Qos WriterQos(const TopicSpec& topic);

// kMember: reliable; kLatestState: transient-local, keep-last 1; kData: volatile, keep-all, at
// most `topic.max_samples` samples held. kObserver: best-effort, volatile, keep-last
// kObserverDepth (matches every writer's QoS and never holds one back).
Qos ReaderQos(const TopicSpec& topic, ReaderKind kind = ReaderKind::kMember);

// Publisher and subscriber QoS: the one partition named `partition` (the run id).
Qos PartitionQos(const std::string& partition);

}  // namespace unthrottle::wire
