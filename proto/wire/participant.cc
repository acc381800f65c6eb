#include "proto/wire/participant.h"

#include <map>
#include <set>

#include "common/mutex.h"
#include "proto/wire/domain_config.h"
#include "proto/wire/error.h"
#include "proto/wire/qos.h"

namespace unthrottle::wire {
namespace {

// The in-process domains of the runs this process takes part in, keyed by their whole
// configuration (so one run with two profiles gets two domains).
class DomainRegistry {
 public:
  static DomainRegistry& Instance() {
    static DomainRegistry* registry = new DomainRegistry();  // outlives static destructors
    return *registry;
  }

  // The domain for `config`, created on first use. Throws WireError.
  dds_domainid_t Acquire(const std::string& config, const ParticipantOptions& options)
      UNTHROTTLE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    auto found = domains_.find(config);
    if (found != domains_.end()) {
      ++found->second.users;
      return found->second.id;
    }
    for (dds_domainid_t id = 0; id < kMaxLocalDomains; ++id) {
      if (ids_in_use_.count(id)) continue;
      const dds_entity_t domain = dds_create_domain(id, config.c_str());
      // Taken by a domain made elsewhere in the process (e.g. an implicit default domain).
      if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) continue;
      if (domain < 0) {
        throw WireError("run " + options.run_id + ": cannot create the DDS domain from profile " +
                        ProfilePath(options.profile).string() + ": " + dds_strretcode(domain) +
                        " (Cyclone's own message above says why)");
      }
      domains_.emplace(config, Entry{domain, id, 1});
      ids_in_use_.insert(id);
      return id;
    }
    throw WireError("run " + options.run_id + ": all " + std::to_string(kMaxLocalDomains) +
                    " in-process DDS domains are in use");
  }

  void Release(const std::string& config) UNTHROTTLE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    auto found = domains_.find(config);
    if (found == domains_.end() || --found->second.users > 0) return;
    dds_delete(found->second.handle);
    ids_in_use_.erase(found->second.id);
    domains_.erase(found);
  }

 private:
  // In-process ids only (on the network every domain uses ParticipantOptions::domain_id);
  // the secure profile's governance and permissions cover the same range.
  static constexpr dds_domainid_t kMaxLocalDomains = 231;

  struct Entry {
    dds_entity_t handle;
    dds_domainid_t id;
    int users;
  };

  Mutex mutex_;
  std::map<std::string, Entry> domains_ UNTHROTTLE_GUARDED_BY(mutex_);
  std::set<dds_domainid_t> ids_in_use_ UNTHROTTLE_GUARDED_BY(mutex_);
};

}  // namespace

Participant::Participant(const ParticipantOptions& options)
    : options_(options), domain_key_(DomainConfig(options)) {
  local_domain_ = DomainRegistry::Instance().Acquire(domain_key_, options_);
  Qos qos(dds_create_qos());
  if (!options_.sender.empty()) dds_qset_entity_name(qos.get(), options_.sender.c_str());
  participant_ = dds_create_participant(local_domain_, qos.get(), nullptr);
  if (participant_ < 0) {
    const dds_return_t error = participant_;
    DomainRegistry::Instance().Release(domain_key_);
    throw WireError("run " + options_.run_id +
                    ": cannot create the DDS participant: " + dds_strretcode(error));
  }
  if (!options_.in_process_topics.empty()) bus_ = InProcessBus::Of(options_.run_id);
}

InProcessTopic* Participant::InProcess(const TopicSpec& topic) const {
  if (!bus_) return nullptr;
  for (const std::string& name : options_.in_process_topics)
    if (name == topic.name) return &bus_->Topic(name);
  return nullptr;
}

Participant::~Participant() {
  dds_delete(participant_);
  DomainRegistry::Instance().Release(domain_key_);
}

}  // namespace unthrottle::wire
