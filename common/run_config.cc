#include "common/run_config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/stubs/strutil.h>
#include <google/protobuf/text_format.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace unthrottle {
namespace {

using google::protobuf::TextFormat;

class CollectFirstError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (error_) return;
    error_ = Located(line, column, message);
    line_ = line;
    column_ = column;
    message_ = message;
  }
  void AddWarning(int line, int column, const std::string& message) override {}
  const std::optional<std::string>& error() const { return error_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

  // Lines and columns from the tokenizer are zero-based.
  static std::string Located(int line, int column, const std::string& message) {
    return std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }

 private:
  std::optional<std::string> error_;
  int line_ = 0;
  int column_ = 0;
  std::string message_;
};

class IgnoreErrors : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {}
};

// The dotted path of the field whose value starts at (line, column) (zero-based), e.g.
// "sac.batch_size" for a value the parser rejected; nullopt if the position is not a value.
// The parser's own message ("Expected integer, got: ...") names no field.
std::optional<std::string> FieldOfValueAt(const std::string& text, int line, int column) {
  google::protobuf::io::ArrayInputStream input(text.data(), static_cast<int>(text.size()));
  IgnoreErrors ignore;
  google::protobuf::io::Tokenizer tokenizer(&input, &ignore);
  std::vector<std::string> scopes;
  std::string identifier, field;
  bool at_value = false;
  while (tokenizer.Next()) {
    const auto& token = tokenizer.current();
    if (token.line > line || (token.line == line && token.column >= column)) break;
    const bool was_identifier = token.type == google::protobuf::io::Tokenizer::TYPE_IDENTIFIER;
    if (token.text == ":") {
      field = identifier;
    } else if (token.text == "{" || token.text == "<") {
      scopes.push_back(identifier);
    } else if ((token.text == "}" || token.text == ">") && !scopes.empty()) {
      scopes.pop_back();
    }
    at_value = token.text == ":";
    identifier = was_identifier ? token.text : "";
  }
  if (!at_value || field.empty()) return std::nullopt;
  std::string path;
  for (const std::string& scope : scopes) path += scope + ".";
  return path + field;
}

// The fields that moved, by old path: EnvConfig reserves the old names, which protobuf's
// text parser skips without a word, so a config that still uses one must be stopped here.
const std::map<std::string, std::string>& MovedFields() {
  static const std::map<std::string, std::string> moved = {
      {"env.pendulum_g", "env.pendulum.g"},
      {"env.python_module", "env.python.module"},
      {"env.python_class", "env.python.callable"},
      {"env.python_kwargs", "env.python.kwargs"},
      {"env.python_path", "env.python.path"},
      {"env.python_executable", "env.python.executable"},
      {"env.python_timeout_s", "env.python.timeout_s"},
      {"env.python_eval_episodes", "env.python.eval_episodes"},
      {"env.crash_info_keys", "env.python.crash_info_keys"},
      {"env.out_of_road_info_keys", "env.python.out_of_road_info_keys"},
      {"env.score_info_key", "env.python.score_info_key"},
  };
  return moved;
}

// A field written under a name that moved: where the name starts (zero-based) and
// "env.pendulum_g is now env.pendulum.g ...".
struct MovedField {
  int line;
  int column;
  std::string message;
};

// The first field of text-format `text` written under a name that moved.
std::optional<MovedField> FindMovedField(const std::string& text) {
  google::protobuf::io::ArrayInputStream input(text.data(), static_cast<int>(text.size()));
  IgnoreErrors ignore;
  google::protobuf::io::Tokenizer tokenizer(&input, &ignore);
  std::vector<std::string> scopes;
  std::string field;
  while (tokenizer.Next()) {
    const auto& token = tokenizer.current();
    const auto& before = tokenizer.previous();
    const bool opens = token.text == "{" || token.text == "<";
    // A field name is an identifier followed by ':' or by the brace of its message.
    if ((token.text == ":" || opens) &&
        before.type == google::protobuf::io::Tokenizer::TYPE_IDENTIFIER) {
      field = before.text;
      std::string path;
      for (const std::string& scope : scopes) path += scope + ".";
      path += field;
      const auto moved = MovedFields().find(path);
      if (moved != MovedFields().end()) {
        return MovedField{before.line, before.column,
                          path + " is now " + moved->second +
                              " (each environment's settings have their own message)"};
      }
    }
    if (opens) {
      scopes.push_back(field);
    } else if ((token.text == "}" || token.text == ">") && !scopes.empty()) {
      scopes.pop_back();
    }
  }
  return std::nullopt;
}

std::optional<FieldProblem> Problem(std::string path, std::string message) {
  return FieldProblem{std::move(path), std::move(message)};
}

std::string Num(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

std::optional<FieldProblem> FindSacProblem(const config::SacConfig& sac) {
  for (int size : sac.hidden())
    if (size <= 0) return Problem("sac.hidden", "layer sizes must be positive (got " + Num(size) + ")");
  if (!(sac.learning_rate() > 0)) return Problem("sac.learning_rate", "must be positive (got " + Num(sac.learning_rate()) + ")");
  if (!(sac.gamma() >= 0 && sac.gamma() <= 1)) return Problem("sac.gamma", "must be in [0, 1] (got " + Num(sac.gamma()) + ")");
  if (!(sac.tau() > 0 && sac.tau() <= 1)) return Problem("sac.tau", "must be in (0, 1] (got " + Num(sac.tau()) + ")");
  if (sac.batch_size() <= 0) return Problem("sac.batch_size", "must be positive (got " + Num(sac.batch_size()) + ")");
  if (!std::isfinite(sac.initial_log_alpha())) return Problem("sac.initial_log_alpha", "must be finite");
  if (!(sac.a_on() >= 0 && sac.a_on() <= 1)) return Problem("sac.a_on", "must be in [0, 1] (got " + Num(sac.a_on()) + ")");
  if (!(sac.delta() >= 0 && sac.delta() <= 1 - sac.a_on()))
    return Problem("sac.delta", "must be in [0, 1 - a_on] (got " + Num(sac.delta()) + ")");
  for (int dim : sac.bypass_dims())
    if (dim < 0) return Problem("sac.bypass_dims", "dimensions must be >= 0 (got " + Num(dim) + ")");
  if (sac.backend() != "torch" && sac.backend() != "eigen")
    return Problem("sac.backend", "must be \"torch\" or \"eigen\" (got \"" + sac.backend() + "\")");
  if (sac.num_threads() < 0) return Problem("sac.num_threads", "must be 0 (auto) or positive (got " + Num(sac.num_threads()) + ")");
  if (sac.weights_every() <= 0) return Problem("sac.weights_every", "must be positive (got " + Num(sac.weights_every()) + ")");
  if (sac.prefetch() <= 0) return Problem("sac.prefetch", "must be positive (got " + Num(sac.prefetch()) + ")");
  if (sac.checkpoint_every() < 0) return Problem("sac.checkpoint_every", "must be >= 0");
  return std::nullopt;
}

// Serial mode is lockstep written as one loop (deploy/serial_host.h): the settings whose
// values make a run lockstep, and what they must be there.
std::optional<FieldProblem> FindSerialProblem(const config::RunConfig& c) {
  if (c.mode() != "serial") return std::nullopt;
  const std::string why = " in serial mode, which runs lockstep only (got ";
  if (c.actor().num_actors() != 1)
    return Problem("actor.num_actors", "must be 1" + why + Num(c.actor().num_actors()) + ")");
  if (c.replay().updates_per_step() != 1.0)
    return Problem("replay.updates_per_step",
                   "must be 1" + why + Num(c.replay().updates_per_step()) + ")");
  if (c.replay().max_step_lead() != 1)
    return Problem("replay.max_step_lead",
                   "must be 1" + why + Num(c.replay().max_step_lead()) + ")");
  if (c.actor().max_weight_lag() != 0)
    return Problem("actor.max_weight_lag",
                   "must be 0" + why + Num(c.actor().max_weight_lag()) + ")");
  return std::nullopt;
}

namespace {

// Consistency rules; each names the offending field by its path.
std::optional<FieldProblem> FindProblem(const config::RunConfig& c) {
  if (c.total_steps() <= 0) return Problem("total_steps", "must be positive (got " + Num(c.total_steps()) + ")");
  if (c.mode() != "embedded" && c.mode() != "process" && c.mode() != "serial")
    return Problem("mode",
                   "must be \"embedded\", \"process\" or \"serial\" (got \"" + c.mode() + "\")");
  if (std::optional<FieldProblem> serial_problem = FindSerialProblem(c)) return serial_problem;
  if (std::optional<FieldProblem> sac_problem = FindSacProblem(c.sac())) return sac_problem;
  const auto& replay = c.replay();
  if (replay.capacity() <= 0) return Problem("replay.capacity", "must be positive (got " + Num(replay.capacity()) + ")");
  if (replay.learning_starts() < 0) return Problem("replay.learning_starts", "must be >= 0");
  if (!(replay.updates_per_step() > 0 && std::isfinite(replay.updates_per_step())))
    return Problem("replay.updates_per_step", "must be positive (got " + Num(replay.updates_per_step()) + ")");
  if (replay.max_step_lead() <= 0) return Problem("replay.max_step_lead", "must be positive (got " + Num(replay.max_step_lead()) + ")");
  if (replay.snapshot_every_s() < 0) return Problem("replay.snapshot_every_s", "must be >= 0");
  const auto& actor = c.actor();
  if (actor.num_actors() <= 0) return Problem("actor.num_actors", "must be positive (got " + Num(actor.num_actors()) + ")");
  if (actor.envs_per_actor() <= 0) return Problem("actor.envs_per_actor", "must be positive (got " + Num(actor.envs_per_actor()) + ")");
  if (actor.max_weight_lag() < 0) return Problem("actor.max_weight_lag", "must be >= 0");
  if (actor.flush_transitions() <= 0) return Problem("actor.flush_transitions", "must be positive");
  if (!(actor.flush_ms() >= 0)) return Problem("actor.flush_ms", "must be >= 0");
  if (actor.blame_history() < 0) return Problem("actor.blame_history", "must be >= 0");
  if (c.actor().max_weight_lag() < c.sac().weights_every() - 1)
    return Problem("actor.max_weight_lag", "must be at least sac.weights_every - 1, or actors wait for weights that are never sent");
  if (c.env().has_obs_dim() && c.env().obs_dim() <= 0) return Problem("env.obs_dim", "must be positive");
  if (c.env().has_act_dim() && c.env().act_dim() <= 0) return Problem("env.act_dim", "must be positive");
  if (c.eval().eval_every() <= 0) return Problem("eval.eval_every", "must be positive (got " + Num(c.eval().eval_every()) + ")");
  const std::string& profile = c.dds().profile();
  if (profile != "loopback" && profile != "multihost" && profile != "secure" && profile != "shm")
    return Problem("dds.profile", "must be loopback, multihost, secure or shm (got \"" + profile + "\")");
  if (c.dds().domain_id() < 0 || c.dds().domain_id() > 230)
    return Problem("dds.domain_id", "must be in [0, 230]");
  const double lost_after = c.dds().replay_learner_lost_after_s();
  if (!(lost_after >= 2 && std::isfinite(lost_after)))
    return Problem("dds.replay_learner_lost_after_s",
                   "must be at least 2 seconds and finite: the roles hear from each other about "
                   "once a second, so a shorter silence is no loss (got " + Num(lost_after) + ")");
  const std::string& transport = c.dds().embedded_transport();
  if (transport != "in_process" && transport != "dds")
    return Problem("dds.embedded_transport", "must be in_process or dds (got \"" + transport + "\")");
  return std::nullopt;
}

// Where a field path was written in the parsed text, if it was.
std::optional<std::pair<int, int>> Locate(const TextFormat::ParseInfoTree& tree,
                                          const google::protobuf::Descriptor& type,
                                          const std::string& path) {
  const TextFormat::ParseInfoTree* node = &tree;
  const google::protobuf::Descriptor* descriptor = &type;
  std::istringstream parts(path);
  std::string part;
  std::vector<std::string> names;
  while (std::getline(parts, part, '.')) names.push_back(part);
  for (size_t i = 0; i < names.size(); ++i) {
    const auto* field = descriptor->FindFieldByName(names[i]);
    if (!field) return std::nullopt;
    if (i + 1 == names.size()) {
      const auto location = node->GetLocation(field, field->is_repeated() ? 0 : -1);
      if (location.line < 0) return std::nullopt;
      return std::make_pair(location.line, location.column);
    }
    node = node->GetTreeForNested(field, -1);
    descriptor = field->message_type();
    if (!node || !descriptor) return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

config::RunConfig ParseRunConfig(const std::string& text, const std::string& source) {
  if (auto moved = FindMovedField(text)) {
    throw ConfigError(source + ":" +
                      CollectFirstError::Located(moved->line, moved->column, moved->message));
  }
  config::RunConfig config;
  TextFormat::Parser parser;
  CollectFirstError errors;
  TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &config)) {
    if (!errors.error()) throw ConfigError(source + ":0:0: could not parse");
    if (auto field = FieldOfValueAt(text, errors.line(), errors.column())) {
      throw ConfigError(source + ":" +
                        CollectFirstError::Located(errors.line(), errors.column(),
                                                   *field + ": " + errors.message()));
    }
    throw ConfigError(source + ":" + *errors.error());
  }
  if (auto found = FindProblem(config)) {
    const auto where = Locate(tree, *config::RunConfig::descriptor(), found->path);
    const std::string position =
        where ? CollectFirstError::Located(where->first, where->second, "") : std::string();
    throw ConfigError(source + ":" + position + found->path + ": " + found->message);
  }
  return config;
}

config::RunConfig LoadRunConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open configuration file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseRunConfig(text.str(), path);
}

void ApplyOverrides(const std::vector<std::string>& overrides, config::RunConfig& config) {
  for (const std::string& item : overrides) {
    const auto equals = item.find('=');
    if (equals == std::string::npos || equals == 0)
      throw ConfigError("override \"" + item + "\": expected field.path=value");
    const std::string path = item.substr(0, equals);
    const std::string value = item.substr(equals + 1);
    // "a.b.c=v" becomes the text "a { b { c: v } }", merged over the config.
    std::vector<std::string> names;
    std::istringstream parts(path);
    std::string part;
    while (std::getline(parts, part, '.')) names.push_back(part);
    const auto as_text = [&names](const std::string& value_text) {
      std::string text;
      for (size_t i = 0; i + 1 < names.size(); ++i) text += names[i] + " { ";
      text += names.back() + ": " + value_text;
      for (size_t i = 0; i + 1 < names.size(); ++i) text += " }";
      return text;
    };
    if (auto moved = FindMovedField(as_text(value)))
      throw ConfigError("override \"" + item + "\": " + moved->message);
    // A repeated field given anew replaces the old list instead of appending to it.
    const google::protobuf::Descriptor* descriptor = config::RunConfig::descriptor();
    google::protobuf::Message* target = &config;
    std::string value_text = value;
    for (size_t i = 0; i < names.size(); ++i) {
      const auto* field = descriptor->FindFieldByName(names[i]);
      if (!field) throw ConfigError("override \"" + item + "\": no field \"" + names[i] + "\"");
      if (i + 1 == names.size()) {
        if (field->is_repeated()) target->GetReflection()->ClearField(target, field);
        // A shell strips the quotes of mode="process"; a bare word is the string itself.
        const bool quoted = !value.empty() && (value.front() == '"' || value.front() == '\'');
        if (field->type() == google::protobuf::FieldDescriptor::TYPE_STRING &&
            !field->is_repeated() && !quoted)
          value_text = "\"" + google::protobuf::CEscape(value) + "\"";
      } else {
        if (field->type() != google::protobuf::FieldDescriptor::TYPE_MESSAGE)
          throw ConfigError("override \"" + item + "\": \"" + names[i] + "\" is not a message");
        target = target->GetReflection()->MutableMessage(target, field);
        descriptor = field->message_type();
      }
    }
    const std::string text = as_text(value_text);
    TextFormat::Parser parser;
    CollectFirstError errors;
    parser.RecordErrorsTo(&errors);
    parser.AllowPartialMessage(true);
    if (!parser.MergeFromString(text, &config))
      throw ConfigError("override \"" + item + "\": " + errors.error().value_or("invalid value"));
  }
  ValidateRunConfig(config);
}

void ValidateRunConfig(const config::RunConfig& config) {
  if (auto found = FindProblem(config)) throw ConfigError(found->path + ": " + found->message);
}

std::string FormatRunConfig(const config::RunConfig& config) {
  // Fill every default in explicitly so the printed file says exactly what was used.
  config::RunConfig filled = config;
  std::vector<google::protobuf::Message*> stack{&filled};
  while (!stack.empty()) {
    google::protobuf::Message* message = stack.back();
    stack.pop_back();
    const auto* descriptor = message->GetDescriptor();
    const auto* reflection = message->GetReflection();
    for (int i = 0; i < descriptor->field_count(); ++i) {
      const auto* field = descriptor->field(i);
      if (field->is_repeated() || reflection->HasField(*message, field)) {
        if (field->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE && !field->is_repeated())
          stack.push_back(reflection->MutableMessage(message, field));
        continue;
      }
      if (field->type() == google::protobuf::FieldDescriptor::TYPE_MESSAGE) {
        stack.push_back(reflection->MutableMessage(message, field));
        continue;
      }
      if (!field->has_default_value()) continue;
      switch (field->cpp_type()) {
        using F = google::protobuf::FieldDescriptor;
        case F::CPPTYPE_INT32: reflection->SetInt32(message, field, field->default_value_int32()); break;
        case F::CPPTYPE_INT64: reflection->SetInt64(message, field, field->default_value_int64()); break;
        case F::CPPTYPE_UINT32: reflection->SetUInt32(message, field, field->default_value_uint32()); break;
        case F::CPPTYPE_UINT64: reflection->SetUInt64(message, field, field->default_value_uint64()); break;
        case F::CPPTYPE_DOUBLE: reflection->SetDouble(message, field, field->default_value_double()); break;
        case F::CPPTYPE_FLOAT: reflection->SetFloat(message, field, field->default_value_float()); break;
        case F::CPPTYPE_BOOL: reflection->SetBool(message, field, field->default_value_bool()); break;
        case F::CPPTYPE_STRING: reflection->SetString(message, field, field->default_value_string()); break;
        case F::CPPTYPE_ENUM: reflection->SetEnum(message, field, field->default_value_enum()); break;
        default: break;
      }
    }
  }
  std::string text;
  TextFormat::PrintToString(filled, &text);
  return text;
}

std::vector<int> HiddenSizes(const config::SacConfig& sac) {
  if (sac.hidden().empty()) return {64, 64};
  return {sac.hidden().begin(), sac.hidden().end()};
}

std::chrono::steady_clock::duration ReplayLearnerLostAfter(const config::RunConfig& config) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config.dds().replay_learner_lost_after_s()));
}

int MachineCores() { return static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN))); }

std::string ResolveLearnerThreads(config::RunConfig& config, int parallel_runs) {
  config::SacConfig& sac = *config.mutable_sac();
  if (sac.num_threads() > 0) return std::to_string(sac.num_threads()) + " (sac.num_threads)";
  if (config.mode() == "serial") {
    sac.set_num_threads(1);
    return "1 (auto: serial mode runs on one thread)";
  }
  const int cores = MachineCores(), runs = std::max(1, parallel_runs);
  if (sac.backend() == "torch") {
    sac.set_num_threads(1);
    return "1 (auto: the torch backend runs on one thread)";
  }
  sac.set_num_threads(std::max(1, cores / runs));
  return std::to_string(sac.num_threads()) + " (auto: " + std::to_string(cores) + " cores, " +
         std::to_string(runs) + (runs == 1 ? " run" : " runs") + " at a time)";
}

}  // namespace unthrottle
