#include "common/run_config.h"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace unthrottle {
namespace {

std::string ErrorOf(const std::string& text, const std::string& source = "run.cfg") {
  try {
    ParseRunConfig(text, source);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return "";
}

class ConfigFile : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::temp_directory_path() /
            ("run_config_test-" + std::to_string(getpid()) + ".cfg");
  }
  void TearDown() override { std::filesystem::remove(path_); }
  void Write(const std::string& text) { std::ofstream(path_) << text; }
  std::filesystem::path path_;
};

TEST_F(ConfigFile, InconsistentValueNamesFileLineAndField) {
  Write("seed: 3\ntotal_steps: 1000\nsac { batch_size: 0 }\n");
  try {
    LoadRunConfig(path_.string());
    FAIL() << "batch_size 0 was accepted";
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(path_.string() + ":3:", 0), 0u) << message;
    EXPECT_NE(message.find(": sac.batch_size: must be positive (got 0)"), std::string::npos)
        << message;
  }
}

TEST_F(ConfigFile, UnknownFieldNamesFileLineAndField) {
  Write("seed: 3\n\nreplay {\n  capacity: 10\n  capacty: 10\n}\n");
  try {
    LoadRunConfig(path_.string());
    FAIL() << "an unknown field was accepted";
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(path_.string() + ":5:", 0), 0u) << message;
    EXPECT_NE(message.find("capacty"), std::string::npos) << message;
  }
}

TEST_F(ConfigFile, MissingFileIsNamed) {
  try {
    LoadRunConfig((path_.string() + ".absent"));
    FAIL() << "a missing file was accepted";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find(path_.string() + ".absent"), std::string::npos);
  }
}

TEST_F(ConfigFile, ValidFileLoadsWithDefaultsForWhatItOmits) {
  Write("seed: 7\nsac { hidden: [32, 16] }\nreplay { learning_starts: 50 }\n");
  const config::RunConfig config = LoadRunConfig(path_.string());
  EXPECT_EQ(config.seed(), 7u);
  EXPECT_EQ(HiddenSizes(config.sac()), (std::vector<int>{32, 16}));
  EXPECT_EQ(config.replay().learning_starts(), 50);
  EXPECT_EQ(config.sac().batch_size(), 256);
  EXPECT_EQ(config.dds().profile(), "loopback");
}

TEST_F(ConfigFile, OldFlatEnvFieldIsRejectedNamingFileLineAndItsNewName) {
  Write("seed: 1\nenv {\n  name: \"pendulum\"\n  pendulum_g: 9.8\n}\n");
  try {
    LoadRunConfig(path_.string());
    FAIL() << "env.pendulum_g was accepted";
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.rfind(path_.string() + ":4:3: env.pendulum_g is now env.pendulum.g", 0), 0u)
        << message;
  }
  Write("seed: 1\nenv {\n  name: \"pendulum\"\n  pendulum { g: 9.8 }\n}\n");
  EXPECT_DOUBLE_EQ(LoadRunConfig(path_.string()).env().pendulum().g(), 9.8);
}

// The old names are reserved, which the text parser skips silently: each must be caught.
TEST(RunConfig, EveryReservedEnvFieldNameIsRejectedWithAFieldThatExists) {
  const google::protobuf::Descriptor& env = *config::EnvConfig::descriptor();
  ASSERT_GT(env.reserved_name_count(), 0);
  for (int i = 0; i < env.reserved_name_count(); ++i) {
    const std::string old_name = env.reserved_name(i);
    const std::string message = ErrorOf("seed: 1\nenv { " + old_name + ": 1 }\n");
    const std::string said = "run.cfg:2:7: env." + old_name + " is now env.";
    ASSERT_EQ(message.rfind(said, 0), 0u) << message;
    // The new name, e.g. "python.kwargs", names a field of EnvConfig's sub-messages.
    std::istringstream parts(
        message.substr(said.size(), message.find(' ', said.size()) - said.size()));
    const google::protobuf::Descriptor* scope = &env;
    const google::protobuf::FieldDescriptor* field = nullptr;
    for (std::string part; std::getline(parts, part, '.');) {
      ASSERT_NE(scope, nullptr) << message;
      field = scope->FindFieldByName(part);
      ASSERT_NE(field, nullptr) << part << " in " << message;
      scope = field->message_type();
    }
    EXPECT_NE(field->containing_type(), &env) << message;
  }
}

TEST(RunConfig, SyntaxErrorNamesLineAndColumn) {
  const std::string message = ErrorOf("seed: 1\ntotal_steps: ten\n");
  EXPECT_EQ(message.rfind("run.cfg:2:", 0), 0u) << message;
}

TEST(RunConfig, WrongFieldTypeNamesTheLine) {
  const std::string message = ErrorOf("\n\nsac { batch_size: \"big\" }\n");
  EXPECT_EQ(message.rfind("run.cfg:3:19: sac.batch_size: ", 0), 0u) << message;
  const std::string top = ErrorOf("seed: 1\ntotal_steps: ten\n");
  EXPECT_EQ(top.rfind("run.cfg:2:14: total_steps: ", 0), 0u) << top;
}

TEST(RunConfig, CrossFieldRuleNamesTheFieldItBlames) {
  const std::string message = ErrorOf("sac { weights_every: 4 }\nactor { max_weight_lag: 1 }\n");
  EXPECT_EQ(message.rfind("run.cfg:2:", 0), 0u) << message;
  EXPECT_NE(message.find("actor.max_weight_lag: must be at least sac.weights_every - 1"),
            std::string::npos)
      << message;
}

TEST(RunConfig, UnknownDdsProfileIsRejected) {
  const std::string message = ErrorOf("dds { profile: \"fast\" }\n");
  EXPECT_NE(message.find("dds.profile"), std::string::npos) << message;
}

TEST(RunConfig, EmbeddedTransportIsInProcessByDefaultAndOnlyInProcessOrDds) {
  EXPECT_EQ(ParseRunConfig("", "run.cfg").dds().embedded_transport(), "in_process");
  EXPECT_EQ(
      ParseRunConfig("dds { embedded_transport: \"dds\" }\n", "run.cfg").dds().embedded_transport(),
      "dds");
  const std::string message = ErrorOf("seed: 1\ndds { embedded_transport: \"shm\" }\n");
  EXPECT_EQ(message.rfind("run.cfg:2:", 0), 0u) << message;
  EXPECT_NE(message.find("dds.embedded_transport: must be in_process or dds (got \"shm\")"),
            std::string::npos)
      << message;
}

TEST(RunConfig, ReplayLearnerLostAfterIsSixtySecondsByDefaultAndAtLeastTwo) {
  EXPECT_EQ(ReplayLearnerLostAfter(ParseRunConfig("", "run.cfg")), std::chrono::seconds(60));
  EXPECT_EQ(ReplayLearnerLostAfter(
                ParseRunConfig("dds { replay_learner_lost_after_s: 2.5 }\n", "run.cfg")),
            std::chrono::milliseconds(2500));
  for (const char* value : {"1.5", "-3", "inf", "nan"}) {
    const std::string message =
        ErrorOf(std::string("seed: 1\ndds { replay_learner_lost_after_s: ") + value + " }\n");
    EXPECT_EQ(message.rfind("run.cfg:2:", 0), 0u) << message;
    EXPECT_NE(message.find("dds.replay_learner_lost_after_s: must be at least 2 seconds"),
              std::string::npos)
        << message;
  }
}

TEST(ApplyOverrides, SetsNestedScalarsAndReplacesLists) {
  config::RunConfig config = ParseRunConfig("sac { hidden: [64, 64] }\n", "base");
  ApplyOverrides({"sac.batch_size=128", "sac.hidden=[32]", "replay.updates_per_step=0.5",
                  "dds.profile=\"multihost\"", "seed=9"},
                 config);
  EXPECT_EQ(config.sac().batch_size(), 128);
  EXPECT_EQ(HiddenSizes(config.sac()), std::vector<int>{32});
  EXPECT_DOUBLE_EQ(config.replay().updates_per_step(), 0.5);
  EXPECT_EQ(config.dds().profile(), "multihost");
  EXPECT_EQ(config.seed(), 9u);
}

// What a shell leaves of --set mode="process" is mode=process: a bare word for a string field
// is that string; quoted it is the same, and an embedded quote stays part of it.
TEST(ApplyOverrides, AStringFieldTakesABareWordAsTheString) {
  config::RunConfig config;
  ApplyOverrides({"mode=process"}, config);
  EXPECT_EQ(config.mode(), "process");
  ApplyOverrides({"mode=\"embedded\"", "sac.warm_start=/tmp/a \"b\".ckpt"}, config);
  EXPECT_EQ(config.mode(), "embedded");
  EXPECT_EQ(config.sac().warm_start(), "/tmp/a \"b\".ckpt");
  EXPECT_THROW(ApplyOverrides({"mode=cluster"}, config), ConfigError) << "still validated";
}

TEST(ApplyOverrides, RejectsUnknownFieldsNamingTheOverride) {
  config::RunConfig config;
  try {
    ApplyOverrides({"sac.batchsize=128"}, config);
    FAIL() << "an unknown field was accepted";
  } catch (const ConfigError& error) {
    EXPECT_NE(
        std::string(error.what()).find("override \"sac.batchsize=128\": no field \"batchsize\""),
        std::string::npos)
        << error.what();
  }
}

TEST(ApplyOverrides, RejectsAnOldFlatEnvFieldNamingTheOverrideAndItsNewName) {
  for (const std::string& item :
       {std::string("env.python_kwargs={}"), std::string("env={python_kwargs: \"{}\"}")}) {
    config::RunConfig config;
    try {
      ApplyOverrides({item}, config);
      FAIL() << item << " was accepted";
    } catch (const ConfigError& error) {
      EXPECT_EQ(
          std::string(error.what())
              .rfind("override \"" + item + "\": env.python_kwargs is now env.python.kwargs", 0),
          0u)
          << error.what();
    }
  }
  config::RunConfig config;
  ApplyOverrides({"env.python.kwargs='{\"id\": 3}'"}, config);
  EXPECT_EQ(config.env().python().kwargs(), "{\"id\": 3}");
}

TEST(ApplyOverrides, RejectsMalformedAndInconsistentOverrides) {
  config::RunConfig config;
  EXPECT_THROW(ApplyOverrides({"sac.batch_size"}, config), ConfigError);
  EXPECT_THROW(ApplyOverrides({"sac.batch_size=many"}, config), ConfigError);
  EXPECT_THROW(ApplyOverrides({"seed.value=1"}, config), ConfigError);
  try {
    ApplyOverrides({"sac.batch_size=0"}, config);
    FAIL() << "batch_size 0 was accepted";
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("sac.batch_size: must be positive"), std::string::npos)
        << error.what();
  }
}

TEST(FormatRunConfig, PrintsEveryDefaultAndParsesBackToTheSameConfig) {
  const config::RunConfig config = ParseRunConfig("seed: 5\nsac { hidden: [8] }\n", "base");
  const std::string text = FormatRunConfig(config);
  EXPECT_NE(text.find("batch_size: 256"), std::string::npos) << text;
  EXPECT_NE(text.find("profile: \"loopback\""), std::string::npos) << text;
  const config::RunConfig reparsed = ParseRunConfig(text, "formatted");
  EXPECT_EQ(reparsed.seed(), 5u);
  EXPECT_EQ(FormatRunConfig(reparsed), text);
}

}  // namespace
}  // namespace unthrottle
