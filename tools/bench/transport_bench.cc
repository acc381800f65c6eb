// unthrottle-bench-transport: how fast our wire moves the run's real messages between two
// processes on this machine, beside what Cyclone's own ddsperf reaches with samples of the
// same size over the same profile, in the same run.
//
// For each message kind: this process publishes one message over and over for --seconds
// (Publisher<Msg>::Publish, or PublishBatched for "toy-batched": protobuf serialisation,
// envelope, reliable keep-all kData QoS) to a copy of itself started as the receiver
// (Subscriber<Msg>::Poll woken by a WaitSet: take, checks, protobuf parse). When every
// message is acknowledged, a Control STOP on a second topic ends the receiver, which reports
// the rate of what arrived after its first --warmup seconds. Then `ddsperf pub size N` and
// `ddsperf sub` (reliable, keep-all) run with CYCLONEDDS_URI set to the same configuration
// (wire::DomainConfig, with a tag of their own); their rate is taken from the receive totals
// ddsperf prints each second, between the first and the second-to-last report (the first and
// last seconds are partial). --rounds alternates the two and keeps the better of each, and
// the CPU time of both processes per delivered message is shown beside the rates: on a
// shared machine the rates are noisy, the CPU cost much less so.

#include <limits.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "proto/wire/domain_config.h"
#include "proto/wire/pubsub.h"
#include "proto/wire/waitset.h"
#include "common/child_process.h"
#include "common/this_binary.h"
#include "unthrottle/messages.pb.h"

namespace unthrottle::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr wire::TopicSpec kDataTopic{"bench_data", wire::TopicKind::kData};
constexpr wire::TopicSpec kDoneTopic{"bench_done", wire::TopicKind::kData};
constexpr auto kMatchTimeout = std::chrono::seconds(20);

struct Settings {
  double seconds = 1.5;
  double warmup = 0.5;
  int rounds = 2;
  std::string profile = "loopback";
  // Unicast peers for the profiles without their own (multihost, secure): this host's address.
  std::vector<std::string> peers;
  std::vector<std::string> cases;
};

struct Rate {
  double messages_per_s = 0;
  double megabytes_per_s = 0;
};

// One transition of the toy (obs 2, act 1).
msg::TransitionBatch ToyBatch() {
  msg::TransitionBatch batch;
  batch.set_actor_id(0);
  batch.set_obs_dim(2);
  batch.set_act_dim(1);
  batch.set_count(1);
  for (float value : {0.3f, -0.2f}) {
    batch.add_obs(value);
    batch.add_next_obs(value + 0.01f);
  }
  batch.add_action(0.7f);
  batch.add_mean_action(0.65f);
  batch.add_reward(-1.0f);
  batch.add_terminated(false);
  batch.add_truncated(false);
  batch.add_blame(1.0f);
  batch.add_env_index(0);
  batch.add_episode_id(12);
  batch.add_step_in_episode(34);
  batch.add_policy_version(56);
  batch.set_actor_steps(1234);
  return batch;
}

// 32 transitions of the driving task (obs 259, act 2).
msg::TransitionBatch DriveBatch() {
  constexpr uint32_t kCount = 32, kObs = 259, kAct = 2;
  msg::TransitionBatch batch;
  batch.set_obs_dim(kObs);
  batch.set_act_dim(kAct);
  batch.set_count(kCount);
  for (uint32_t i = 0; i < kCount; ++i) {
    for (uint32_t j = 0; j < kObs; ++j) {
      batch.add_obs(0.001f * static_cast<float>(i * kObs + j));
      batch.add_next_obs(0.002f * static_cast<float>(i * kObs + j));
    }
    for (uint32_t j = 0; j < kAct; ++j) {
      batch.add_action(0.1f * static_cast<float>(j));
      batch.add_mean_action(0.05f * static_cast<float>(j));
      batch.add_blame(static_cast<float>(j % 2));
    }
    batch.add_reward(0.5f);
    batch.add_terminated(false);
    batch.add_truncated(i == kCount - 1);
    batch.add_env_index(i % 4);
    batch.add_episode_id(100 + i / 8);
    batch.add_step_in_episode(i);
    batch.add_policy_version(7);
  }
  batch.set_actor_steps(100000);
  return batch;
}

// A learner batch of the driving task filling 512 KiB (249 rows of obs 259, act 2).
msg::SampleBatch LargeSampleBatch() {
  constexpr uint32_t kObs = 259, kAct = 2;
  constexpr uint32_t kRows = 512 * 1024 / (4 * (2 * kObs + 2 * kAct + 3));
  msg::SampleBatch batch;
  batch.set_request_index(1);
  batch.set_batch_size(kRows);
  batch.set_obs_dim(kObs);
  batch.set_act_dim(kAct);
  batch.set_env_steps(5000);
  for (uint32_t r = 0; r < kRows; ++r) {
    for (uint32_t j = 0; j < kObs; ++j) {
      batch.add_obs(0.001f * static_cast<float>(r + j));
      batch.add_next_obs(0.002f * static_cast<float>(r + j));
    }
    for (uint32_t j = 0; j < kAct; ++j) {
      batch.add_action(0.1f);
      batch.add_blame(1.0f);
    }
    batch.add_reward(1.0f);
    batch.add_terminated(0);
    batch.add_truncated(0);
  }
  return batch;
}

// An actor for the driving task with hidden layers [170, 170]: about 300 KB of parameters.
msg::PolicyWeights Weights() {
  msg::PolicyWeights weights;
  weights.set_version(42);
  weights.set_obs_dim(259);
  weights.set_act_dim(2);
  auto add = [&weights](const std::string& name, int64_t rows, int64_t cols) {
    msg::Tensor* tensor = weights.add_tensors();
    tensor->set_name(name);
    tensor->add_shape(rows);
    if (cols > 0) tensor->add_shape(cols);
    for (int64_t i = 0; i < rows * (cols > 0 ? cols : 1); ++i)
      tensor->add_data(1e-3f * static_cast<float>(i % 997));
  };
  add("hidden.0.weight", 170, 259);
  add("hidden.0.bias", 170, 0);
  add("hidden.1.weight", 170, 170);
  add("hidden.1.bias", 170, 0);
  for (const char* head : {"mu", "log_std"}) {
    add(std::string(head) + ".weight", 2, 170);
    add(std::string(head) + ".bias", 2, 0);
  }
  return weights;
}

wire::ParticipantOptions Options(const std::string& run_id, const std::string& sender,
                                 const Settings& settings) {
  wire::ParticipantOptions options;
  options.run_id = run_id;
  options.sender = sender;
  options.profile = settings.profile;
  options.peers = settings.peers;
  return options;
}

std::string RunId(const std::string& what) {
  return "bench-" + what + "-" + std::to_string(getpid());
}

// The receiving side. Reports "received TOTAL measured N seconds T size S gaps G rejected R":
// N messages arrived in the T seconds after the first one past the warm-up.
template <class Msg>
int Receive(const std::string& run_id, const Settings& settings) {
  const double warmup = settings.warmup;
  wire::Participant participant(Options(run_id, "bench-receiver", settings));
  wire::Subscriber<Msg> data(participant, kDataTopic);
  wire::Subscriber<msg::Control> done(participant, kDoneTopic);
  wire::WaitSet waitset(participant);
  waitset.Attach(data);
  waitset.Attach(done);
  std::optional<Clock::time_point> warm_from, measure_from, last;
  uint64_t total = 0, measured = 0, size = 0;
  for (;;) {
    if (waitset.Wait(std::chrono::seconds(30)).empty()) {
      std::fprintf(stderr, "receiver: nothing for 30 s\n");
      return 2;
    }
    const bool stop = done.Poll().has_value();
    while (auto message = data.Poll()) {
      const auto now = Clock::now();
      ++total;
      if (!warm_from)
        warm_from = now + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(warmup));
      if (now < *warm_from) continue;
      if (!measure_from) {
        measure_from = now;
        size = message->message.ByteSizeLong();
      } else {
        ++measured;
        last = now;
      }
    }
    if (stop) break;
  }
  const double seconds = last ? std::chrono::duration<double>(*last - *measure_from).count() : 0;
  std::printf("received %llu measured %llu seconds %.6f size %llu gaps %llu rejected %llu\n",
              static_cast<unsigned long long>(total), static_cast<unsigned long long>(measured),
              seconds, static_cast<unsigned long long>(size),
              static_cast<unsigned long long>(data.stats().gaps),
              static_cast<unsigned long long>(data.stats().rejected()));
  return 0;
}

double CpuSecondsOfThisProcess() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& time) { return time.tv_sec + 1e-6 * time.tv_usec; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

struct Measurement {
  Rate rate;
  double cpu_us_per_message = 0;  // both processes, all their threads
  uint64_t losses = 0;            // ours: gaps + rejected; ddsperf: lost
  double retransmitted_mb = 0;    // ours only: Cyclone resent this much
  double throttled_share = 0;     // ours only: share of the publishing time spent blocked
};

template <class Msg>
Measurement MeasureOurs(const std::string& name, const Msg& message, bool batched,
                        const Settings& settings, int round) {
  const double cpu_before = CpuSecondsOfThisProcess();
  const std::string run_id = RunId(name + "-" + std::to_string(round));
  ChildProcess::Outcome received;
  double retransmitted_mb = 0, throttled_share = 0;
  {
    wire::Participant participant(Options(run_id, "bench-sender", settings));
    wire::Publisher<Msg> publisher(participant, kDataTopic);
    wire::Publisher<msg::Control> done(participant, kDoneTopic);
    std::vector<std::string> receiver_args{
        ThisBinary().string(),       "--receive", name,
        "--run",          run_id,      "--profile",
        settings.profile, "--warmup",  std::to_string(settings.warmup)};
    for (const std::string& peer : settings.peers) {
      receiver_args.push_back("--peer");
      receiver_args.push_back(peer);
    }
    ChildProcess receiver(receiver_args, {});
    if (!wire::WaitForMatched(publisher, 1, kMatchTimeout) ||
        !wire::WaitForMatched(done, 1, kMatchTimeout))
      throw std::runtime_error(name + ": the receiver process did not match");
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(settings.seconds));
    if (batched) {
      while (Clock::now() < end) publisher.PublishBatched(message);
    } else {
      while (Clock::now() < end) publisher.Publish(message);
    }
    if (!publisher.WaitForAcknowledgments(std::chrono::seconds(30)))
      throw std::runtime_error(name + ": the receiver did not acknowledge everything");
    const wire::WriterStatistics statistics = publisher.Statistics();
    retransmitted_mb = static_cast<double>(statistics.retransmitted_bytes) / 1e6;
    throttled_share = static_cast<double>(statistics.throttled_ns) / 1e9 / settings.seconds;
    msg::Control stop;
    stop.set_command(msg::Control::COMMAND_STOP);
    done.Publish(stop);
    received = receiver.Finish(std::chrono::seconds(30));
  }
  const double sender_cpu = CpuSecondsOfThisProcess() - cpu_before;
  unsigned long long total = 0, measured = 0, size = 0, gaps = 0, rejected = 0;
  double seconds = 0;
  if (received.status != 0 ||
      std::sscanf(received.output.c_str(),
                  "received %llu measured %llu seconds %lf size %llu gaps %llu rejected %llu",
                  &total, &measured, &seconds, &size, &gaps, &rejected) != 6 ||
      seconds <= 0 || total == 0)
    throw std::runtime_error(name + ": the receiver failed: " + received.output);
  Measurement result;
  result.rate.messages_per_s = static_cast<double>(measured) / seconds;
  result.rate.megabytes_per_s = result.rate.messages_per_s * static_cast<double>(size) / 1e6;
  result.cpu_us_per_message =
      1e6 * (sender_cpu + received.cpu_seconds) / static_cast<double>(total);
  result.losses = gaps + rejected;
  result.retransmitted_mb = retransmitted_mb;
  result.throttled_share = throttled_share;
  return result;
}

// ddsperf reports once a second and the first and last reports are partial: three seconds
// give two whole ones.
int DdsperfSeconds(const Settings& settings) {
  return std::max(3, static_cast<int>(settings.seconds + 1.5));
}

Measurement MeasureDdsperf(const std::string& name, size_t size, const Settings& settings,
                           int round) {
  const std::string config = wire::DomainConfig(
      Options(RunId("ddsperf-" + name + "-" + std::to_string(round)), "ddsperf", settings));
  const std::vector<std::string> env{"CYCLONEDDS_URI=" + config};
  const int duration = DdsperfSeconds(settings);
  ChildProcess sub({"ddsperf", "-D", std::to_string(duration + 1), "-k", "all", "sub"}, env);
  ChildProcess pub({"ddsperf", "-D", std::to_string(duration), "-k", "all", "-Qminmatch:1",
                    "-Qinitwait:20", "pub", "size", std::to_string(std::max<size_t>(size, 12))},
                   env);
  const ChildProcess::Outcome published = pub.Finish(std::chrono::seconds(duration + 30));
  if (published.status != 0)
    throw std::runtime_error("ddsperf pub failed (" + name + "): " + published.output);
  const ChildProcess::Outcome subscribed = sub.Finish(std::chrono::seconds(duration + 30));
  // "[pid] T size S total N lost L delta D lost L rate ...", once a second while data comes.
  std::vector<std::pair<double, unsigned long long>> totals;
  Measurement result;
  std::istringstream lines(subscribed.output);
  for (std::string line; std::getline(lines, line);) {
    double time = 0;
    unsigned size_seen = 0;
    unsigned long long total = 0, lost = 0;
    const size_t close = line.find("] ");
    if (close == std::string::npos ||
        std::sscanf(line.c_str() + close + 2, "%lf size %u total %llu lost %llu", &time, &size_seen,
                    &total, &lost) != 4)
      continue;
    totals.emplace_back(time, total);
    result.losses = lost;
  }
  // The first and last lines are partial seconds: the publisher starts and stops inside them.
  if (totals.size() < 3)
    throw std::runtime_error("ddsperf sub reported too little (" + name +
                             "): " + subscribed.output);
  const auto& [t0, n0] = totals.front();
  const auto& [t1, n1] = totals[totals.size() - 2];
  result.rate.messages_per_s = static_cast<double>(n1 - n0) / (t1 - t0);
  result.rate.megabytes_per_s = result.rate.messages_per_s * static_cast<double>(size) / 1e6;
  result.cpu_us_per_message = 1e6 * (published.cpu_seconds + subscribed.cpu_seconds) /
                              static_cast<double>(totals.back().second);
  return result;
}

// The better of two measurements: interference from other work on the machine only ever
// slows a measurement down.
Measurement Best(const Measurement& a, const Measurement& b) {
  Measurement best = a.rate.messages_per_s >= b.rate.messages_per_s ? a : b;
  // The loss count and the CPU time are over all rounds, not just the faster one.
  best.cpu_us_per_message = std::min(a.cpu_us_per_message, b.cpu_us_per_message);
  best.losses = a.losses + b.losses;
  return best;
}

// `receiver` names the case whose receiving side the child runs (the message type).
template <class Msg>
void Compare(const std::string& name, const std::string& receiver, const std::string& description,
             const Msg& message, bool batched, const Settings& settings) {
  const size_t size = message.ByteSizeLong();
  std::optional<Measurement> ours, reference;
  std::string rounds;
  for (int round = 0; round < settings.rounds; ++round) {
    const Measurement our_round = MeasureOurs(receiver, message, batched, settings, round);
    const Measurement reference_round = MeasureDdsperf(name, size, settings, round);
    ours = ours ? Best(*ours, our_round) : our_round;
    reference = reference ? Best(*reference, reference_round) : reference_round;
    char text[64];
    std::snprintf(text, sizeof(text), " %.0f/%.0f", our_round.rate.messages_per_s,
                  reference_round.rate.messages_per_s);
    rounds += text;
  }
  std::printf(
      "%-11s %-44s %7zu B %10.0f %8.1f %10.0f %8.1f %6.2f %8.1f %8.1f %5llu %5llu %7.1f %5.0f%%\n",
      name.c_str(), description.c_str(), size, ours->rate.messages_per_s,
      ours->rate.megabytes_per_s, reference->rate.messages_per_s, reference->rate.megabytes_per_s,
      ours->rate.messages_per_s / reference->rate.messages_per_s, ours->cpu_us_per_message,
      reference->cpu_us_per_message, static_cast<unsigned long long>(ours->losses),
      static_cast<unsigned long long>(reference->losses), ours->retransmitted_mb,
      100 * ours->throttled_share);
  std::printf("%-11s rounds (ours/ddsperf msg/s):%s\n", "", rounds.c_str());
  std::fflush(stdout);
}

bool Wanted(const Settings& settings, const std::string& name) {
  return settings.cases.empty() ||
         std::find(settings.cases.begin(), settings.cases.end(), name) != settings.cases.end();
}

int Main(int argc, char** argv) {
  Settings settings;
  std::string receive, run_id;
  CLI::App app{"Throughput of the wire between two processes, beside ddsperf's"};
  app.add_option("--seconds", settings.seconds, "publishing time per measurement")
      ->capture_default_str();
  app.add_option("--rounds", settings.rounds, "alternating measurements per case, best kept")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--warmup", settings.warmup, "receiver's start-up seconds left out")
      ->capture_default_str();
  app.add_option("--profile", settings.profile, "DDS profile (deploy/dds/<profile>.xml)")
      ->capture_default_str();
  app.add_option("--peer", settings.peers,
                 "unicast peer, repeatable (multihost/secure: an address of this host)");
  app.add_option("--case", settings.cases,
                 "toy, toy-batched, drive, sample, weights (default: all)");
  app.add_option("--receive", receive, "internal: be the receiver of this case");
  app.add_option("--run", run_id, "internal: the receiver's run id");
  CLI11_PARSE(app, argc, argv);

  if (!receive.empty()) {
    if (receive == "toy" || receive == "drive")
      return Receive<msg::TransitionBatch>(run_id, settings);
    if (receive == "sample") return Receive<msg::SampleBatch>(run_id, settings);
    if (receive == "weights") return Receive<msg::PolicyWeights>(run_id, settings);
    std::fprintf(stderr, "unknown case %s\n", receive.c_str());
    return 2;
  }

  std::printf(
      "Two processes on this machine, DDS profile %s (%s).\n"
      "ours:    Publisher<Msg>::Publish -> Subscriber<Msg>::Poll + WaitSet (protobuf, envelope, "
      "reliable keep-all, checks), %.1f s of publishing; rate over what arrives after the "
      "receiver's first %.1f s.\n"
      "ddsperf: `ddsperf -k all pub size <payload>` -> `ddsperf -k all sub` (reliable keep-all, "
      "listener; ddsperf always batches writes, so small samples share datagrams as with "
      "PublishBatched), same profile, %d s; rate between its first and second-to-last "
      "report.\n"
      "%d alternating rounds per case; the faster of each side is shown (other load on the "
      "machine only slows a round down). ratio = ours / ddsperf msg/s. CPU us = user+system "
      "time of both processes per delivered message (lowest round). lost: gaps and rejected "
      "envelopes (ours), lost samples (ddsperf). rexmit: MB Cyclone resent for ours; thrtl: "
      "share of our publishing time blocked on unacknowledged data. MB = 1e6 bytes.\n\n",
      settings.profile.c_str(), wire::ProfilePath(settings.profile).c_str(), settings.seconds,
      settings.warmup, DdsperfSeconds(settings), settings.rounds);
  std::printf("%-11s %-44s %9s %10s %8s %10s %8s %6s %8s %8s %5s %5s %7s %6s\n", "", "", "", "ours",
              "ours", "ddsperf", "ddsperf", "", "ours", "ddsperf", "ours", "dperf", "ours", "ours");
  std::printf("%-11s %-44s %9s %10s %8s %10s %8s %6s %8s %8s %5s %5s %7s %6s\n", "case", "message",
              "payload", "msg/s", "MB/s", "msg/s", "MB/s", "ratio", "CPU us", "CPU us", "lost",
              "lost", "rexmit", "thrtl");
  if (Wanted(settings, "toy"))
    Compare("toy", "toy", "TransitionBatch, toy: 1 x (obs 2, act 1)", ToyBatch(),
            /*batched=*/false, settings);
  if (Wanted(settings, "toy-batched"))
    Compare("toy-batched", "toy", "  the same, PublishBatched", ToyBatch(), /*batched=*/true,
            settings);
  if (Wanted(settings, "drive"))
    Compare("drive", "drive", "TransitionBatch, drive: 32 x (obs 259, act 2)", DriveBatch(),
            /*batched=*/false, settings);
  if (Wanted(settings, "sample"))
    Compare("sample", "sample", "SampleBatch, 249 x (obs 259, act 2)", LargeSampleBatch(),
            /*batched=*/false, settings);
  if (Wanted(settings, "weights"))
    Compare("weights", "weights", "PolicyWeights, hidden [170, 170] on 259", Weights(),
            /*batched=*/false, settings);
  return 0;
}

}  // namespace
}  // namespace unthrottle::bench

int main(int argc, char** argv) {
  try {
    return unthrottle::bench::Main(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "unthrottle-bench-transport: %s\n", error.what());
    return 1;
  }
}
