#include "demcal/calib/run_messages.hpp"

#include <fmt/format.h>
#include <stdexcept>

#include "demcal/calib/run_store.hpp"
#include "demcal/core/error.hpp"
#include "demcal/core/json_field.hpp"

namespace demcal::calib {

using core::get_as;
using core::InputError;
using nlohmann::json;

namespace {

// Every key of `j` must be one of `allowed`; `j` must be an object.
void require_keys(const json& j, const std::string& field, std::initializer_list<const char*> allowed) {
  if (!j.is_object()) throw InputError(field, fmt::format("must be a JSON object, not {}", j.type_name()));
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* a : allowed) known = known || key == a;
    if (!known) throw InputError(field + "." + key, fmt::format("unknown key; allowed keys: {}", fmt::join(allowed, ", ")));
  }
}

const json& required(const json& j, const std::string& field, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(field + "." + key, "is missing");
  return *it;
}

}  // namespace

json request_to_json(const RunRequest& request) {
  return {{"test", request.test},
          {"config", request.config},
          {"params", request.params},
          {"options", request.options}};
}

RunRequest request_from_json(const json& j) {
  require_keys(j, "request", {"test", "config", "params", "options"});
  RunRequest r;
  r.test = get_as<std::string>(required(j, "request", "test"), "request.test");
  r.config = required(j, "request", "config");
  if (!r.config.is_object()) throw InputError("request.config", "must be a JSON object");
  // Both readers name fields from their own root ("parameters[3].value", "run_options.seed").
  try {
    r.params = core::parameter_set_from_json(required(j, "request", "params"));
    r.options = required(j, "request", "options").get<lab::RunOptions>();
  } catch (const InputError& e) {
    throw InputError("request." + e.field(), e.problem());
  }
  return r;
}

json error_to_json(const std::exception_ptr& error) {
  try {
    std::rethrow_exception(error);
  } catch (const InputError& e) {
    return {{"field", e.field()}, {"problem", e.problem()}};
  } catch (const std::exception& e) {
    return {{"message", e.what()}};
  } catch (...) {
    return {{"message", "an exception that is not a std::exception"}};
  }
}

void throw_error_json(const json& error) {
  if (error.is_object() && error.contains("field") && error.contains("problem") && error["field"].is_string() &&
      error["problem"].is_string())
    throw InputError(error["field"].get<std::string>(), error["problem"].get<std::string>());
  if (error.is_object() && error.contains("message") && error["message"].is_string())
    throw std::runtime_error(error["message"].get<std::string>());
  throw std::runtime_error("an error whose description is malformed: " + error.dump());
}

json serve_request(const TestFactory& factory, const json& request) {
  try {
    const RunOutcome out = execute_run(factory, request_from_json(request));
    return {{"responses", out.responses}, {"wall_time", out.wall_time}};
  } catch (...) {
    return {{"error", error_to_json(std::current_exception())}};
  }
}

RunOutcome outcome_from_reply(const json& reply) {
  if (reply.is_object() && reply.contains("error")) throw_error_json(reply["error"]);
  require_keys(reply, "reply", {"responses", "wall_time"});
  RunOutcome out;
  out.responses = responses_from_json(required(reply, "reply", "responses"));
  out.wall_time = get_as<double>(required(reply, "reply", "wall_time"), "reply.wall_time");
  return out;
}

}  // namespace demcal::calib
