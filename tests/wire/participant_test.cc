#include "proto/wire/participant.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "proto/wire/error.h"
#include "tests/wire/fixtures.h"

namespace unthrottle::wire {
namespace {

using testing::Options;
using testing::UniqueRunId;

TEST(Participant, ParticipantsOfOneRunShareAnInProcessDomain) {
  const std::string run = UniqueRunId("share");
  Participant actor(Options(run, "actor/0"));
  Participant replay(Options(run, "replay"));
  EXPECT_EQ(actor.local_domain(), replay.local_domain());
  EXPECT_EQ(actor.run_id(), run);
  EXPECT_EQ(actor.sender(), "actor/0");
}

TEST(Participant, DifferentRunsGetDifferentDomains) {
  Participant a(Options(UniqueRunId("a"), "a"));
  Participant b(Options(UniqueRunId("b"), "b"));
  EXPECT_NE(a.local_domain(), b.local_domain());
}

TEST(Participant, DomainGoesWithTheRunsLastParticipant) {
  const std::string run = UniqueRunId("release");
  dds_domainid_t id;
  {
    Participant first(Options(run, "first"));
    id = first.local_domain();
    {
      Participant second(Options(run, "second"));
      EXPECT_EQ(second.local_domain(), id);
    }
    // Still held by `first`: the id is taken.
    const dds_entity_t clash = dds_create_domain(id, "");
    EXPECT_EQ(clash, DDS_RETCODE_PRECONDITION_NOT_MET);
  }
  const dds_entity_t reused = dds_create_domain(id, "");
  ASSERT_GT(reused, 0) << dds_strretcode(reused);
  dds_delete(reused);
}

TEST(Participant, NamesItselfAfterTheSender) {
  Participant participant(Options(UniqueRunId("name"), "learner"));
  dds_qos_t* qos = dds_create_qos();
  ASSERT_EQ(dds_get_qos(participant.handle(), qos), DDS_RETCODE_OK);
  char* name = nullptr;
  ASSERT_TRUE(dds_qget_entity_name(qos, &name));
  EXPECT_STREQ(name, "learner");
  dds_free(name);
  dds_delete_qos(qos);
}

TEST(Participant, UnreadableProfileFailsNamingItsFile) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wire-bad-profile-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "broken.xml") << "<CycloneDDS><Domain><NoSuchElement>1</NoSuchElement>\n";
  setenv("UNTHROTTLE_DDS_DIR", dir.c_str(), 1);
  ParticipantOptions options = Options(UniqueRunId("broken"), "test");
  options.profile = "broken";
  try {
    Participant participant(options);
    ADD_FAILURE() << "a broken profile was accepted";
  } catch (const WireError& error) {
    EXPECT_NE(std::string(error.what()).find((dir / "broken.xml").string()), std::string::npos)
        << error.what();
  }
  unsetenv("UNTHROTTLE_DDS_DIR");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace unthrottle::wire
