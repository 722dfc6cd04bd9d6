// Run requests and their outcomes as JSON messages, so a run can execute in another process (an MPI rank).
// A reply is {"responses": Responses, "wall_time": s} or {"error": ...} with the error the run threw.
#pragma once
#include <exception>
#include <nlohmann/json.hpp>

#include "demcal/calib/executor.hpp"

namespace demcal::calib {

// {"test", "config", "params": core::ParameterSet JSON, "options": lab::RunOptions JSON}.
nlohmann::json request_to_json(const RunRequest& request);
// The inverse; InputError naming the field ("request.run_options.seed") for anything else.
RunRequest request_from_json(const nlohmann::json& j);

// An exception as a message: {"field", "problem"} for an InputError (so it is raised again as one, with
// its field), {"message"} for anything else.
nlohmann::json error_to_json(const std::exception_ptr& error);
// Throws the error a message describes: InputError(field, problem) or std::runtime_error(message).
[[noreturn]] void throw_error_json(const nlohmann::json& error);

// Executes a request message with `factory` (as run_all's local workers do) and returns the reply;
// every failure, a malformed request included, becomes an error reply instead of an exception.
nlohmann::json serve_request(const TestFactory& factory, const nlohmann::json& request);
// The outcome a reply carries, or throws its error (throw_error_json); InputError("reply...") if malformed.
RunOutcome outcome_from_reply(const nlohmann::json& reply);

}  // namespace demcal::calib
