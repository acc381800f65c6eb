#include "proto/wire/qos.h"

#include <chrono>

namespace unthrottle::wire {
namespace {

dds_duration_t Nanoseconds(std::chrono::milliseconds duration) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(duration).count();
}

Qos Common(const TopicSpec& topic) {
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, Nanoseconds(topic.max_blocking));
  switch (topic.kind) {
    case TopicKind::kLatestState:
      dds_qset_durability(qos.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicKind::kData:
      dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
      break;
  }
  return qos;
}

}  // namespace

Qos WriterQos(const TopicSpec& topic) {
  Qos qos = Common(topic);
  if (topic.kind == TopicKind::kData && topic.writer_depth > 0)
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, topic.writer_depth);
  if (topic.kind == TopicKind::kLatestState) {
    dds_qset_durability_service(qos.get(), /*service_cleanup_delay=*/0, DDS_HISTORY_KEEP_LAST,
                                /*history_depth=*/1, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
  }
  return qos;
}

Qos ReaderQos(const TopicSpec& topic, ReaderKind kind) {
  if (kind == ReaderKind::kObserver) {
    Qos qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kObserverDepth);
    return qos;
  }
  Qos qos = Common(topic);
  if (topic.kind == TopicKind::kData) {
    // The envelope has no key: one instance holds every sample.
    dds_qset_resource_limits(qos.get(), topic.max_samples, /*max_instances=*/1, topic.max_samples);
  }
  return qos;
}

Qos PartitionQos(const std::string& partition) {
  Qos qos(dds_create_qos());
  dds_qset_partition1(qos.get(), partition.c_str());
  return qos;
}

}  // namespace unthrottle::wire
