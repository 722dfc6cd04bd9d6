#include "demcal/mpi/session.hpp"

#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fmt/format.h>
#include <stdexcept>
#include <thread>

#include "demcal/calib/run_messages.hpp"
#include "demcal/core/build_id.hpp"

namespace demcal::mpi {

using nlohmann::json;

namespace {

enum Tag : int { request_tag = 1, reply_tag = 2, stop_tag = 3 };

// Polls `done` until it returns true, sleeping between polls: from 50 µs (an identity run answers in
// well under a millisecond) doubling to 5 ms (negligible beside a DEM run of seconds).
template <class Poll>
void poll_until(Poll done) {
  auto pause = std::chrono::microseconds(50);
  while (!done()) {
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::microseconds(5000));
  }
}

// Diagnostics are free-form text; a stray invalid UTF-8 byte must not lose the reply.
std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

bool launched_by_mpi() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(var) != nullptr) return true;
  return false;
}

std::string rank_name(int rank, const std::string& host) { return fmt::format("rank {} on {}", rank, host); }

Session::Session() {
  int provided = MPI_THREAD_SINGLE;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error("MPI: this MPI library does not provide MPI_THREAD_SERIALIZED, which demcal needs");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  char name[MPI_MAX_PROCESSOR_NAME] = {};
  int length = 0;
  MPI_Get_processor_name(name, &length);
  host_.assign(name, static_cast<std::size_t>(length));

  MPI_Comm node;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
  int ranks_on_node = 1;
  MPI_Comm_size(node, &ranks_on_node);
  MPI_Comm_free(&node);
  // OMP_NUM_THREADS, when set, is what omp_get_max_threads() reports; omp_get_num_procs() honours the
  // affinity mask the launcher gave this rank; hardware_concurrency() counts the whole node.
  const int requested = std::getenv("OMP_NUM_THREADS") != nullptr ? omp_get_max_threads() : 0;
  threads_per_rank_ = calib::threads_per_process(requested, omp_get_num_procs(),
                                                 static_cast<int>(std::thread::hardware_concurrency()), ranks_on_node);
}

Session::~Session() { MPI_Finalize(); }

std::vector<RankInfo> Session::gather(const std::exception_ptr& startup_error) {
  const std::string mine = dump({{"host", host_},
                                 {"build", core::build_id()},
                                 {"error", startup_error ? calib::error_to_json(startup_error) : json()}});
  std::lock_guard lock(mpi_mutex_);
  int length = static_cast<int>(mine.size());
  std::vector<int> lengths(rank_ == 0 ? static_cast<std::size_t>(size_) : 0);
  MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<int> offsets(lengths.size(), 0);
  for (std::size_t r = 1; r < lengths.size(); ++r) offsets[r] = offsets[r - 1] + lengths[r - 1];
  std::string all(lengths.empty() ? 0 : static_cast<std::size_t>(offsets.back() + lengths.back()), '\0');
  MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<RankInfo> ranks;
  for (std::size_t r = 0; r < lengths.size(); ++r) {
    const json j = json::parse(all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(lengths[r])));
    ranks.push_back({static_cast<int>(r), j.at("host"), j.at("build"), j.at("error")});
  }
  return ranks;
}

bool Session::broadcast_go(bool go) {
  std::lock_guard lock(mpi_mutex_);
  int word = go ? 1 : 0;
  MPI_Bcast(&word, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return word == 1;
}

void Session::send(int to, int tag, const std::string& text) {
  MPI_Request request;
  {
    std::lock_guard lock(mpi_mutex_);
    MPI_Isend(text.data(), static_cast<int>(text.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD, &request);
  }
  poll_until([&] {
    std::lock_guard lock(mpi_mutex_);
    int done = 0;
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    return done != 0;
  });
}

std::string Session::receive(int from, int& tag) {
  std::string text;
  poll_until([&] {
    std::lock_guard lock(mpi_mutex_);
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(from, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) return false;
    int length = 0;
    MPI_Get_count(&status, MPI_CHAR, &length);
    text.resize(static_cast<std::size_t>(length));
    // Under the same lock as the probe, and each rank has one thread of rank 0 talking to it, so
    // this receives the probed message.
    MPI_Recv(text.data(), length, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    tag = status.MPI_TAG;
    return true;
  });
  return text;
}

std::vector<calib::RemoteWorker> Session::remote_workers(const std::vector<RankInfo>& ranks) {
  std::vector<calib::RemoteWorker> workers;
  for (int r = 1; r < size_; ++r)
    workers.push_back({rank_name(r, ranks.at(static_cast<std::size_t>(r)).host), [this, r](const calib::RunRequest& request) {
                         send(r, request_tag, dump(calib::request_to_json(request)));
                         int tag = 0;
                         const std::string reply = receive(r, tag);
                         if (tag != reply_tag)
                           throw std::runtime_error(fmt::format("MPI: rank {} sent message tag {} instead of a reply", r, tag));
                         return calib::outcome_from_reply(json::parse(reply));
                       }});
  return workers;
}

void Session::stop_workers() {
  for (int r = 1; r < size_; ++r) send(r, stop_tag, "");
}

void Session::serve(const calib::TestFactory& factory) {
  omp_set_num_threads(threads_per_rank_);
  for (;;) {
    int tag = 0;
    const std::string text = receive(0, tag);
    if (tag == stop_tag) return;
    json reply;
    if (tag != request_tag) {
      reply = {{"error", {{"message", fmt::format("MPI: rank {} got message tag {} instead of a request", rank_, tag)}}}};
    } else {
      const json request = json::parse(text, nullptr, /*allow_exceptions=*/false);
      reply = request.is_discarded()
                  ? json{{"error", {{"message", fmt::format("MPI: rank {} got a request that is not JSON", rank_)}}}}
                  : calib::serve_request(factory, request);
    }
    send(0, reply_tag, dump(reply));
  }
}

}  // namespace demcal::mpi
